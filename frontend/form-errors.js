// The server's 422 messages beside the fields they name. A field's wrapper carries
// data-loc="plan.steps[1].road.phi" (the error's loc without "body"/"query") and holds an
// element .field-error; a message whose field is not on the form goes to the form's own line.

const WHERE = ["body", "query", "path"];
const TYPE_TAGS = new Set(["str", "int", "float", "bool", "list", "dict"]);

/** pydantic names the branch of a union it tried ("str", "InlinePlan"): not a field. */
function isUnionTag(part) {
  return typeof part === "string" && (TYPE_TAGS.has(part) || /^[A-Z]/.test(part));
}

/** ["body", "plan", "InlinePlan", "steps", 1] → "plan.steps[1]". */
function locPath(loc) {
  let path = "";
  for (const part of (loc || []).slice(WHERE.includes((loc || [])[0]) ? 1 : 0)) {
    if (isUnionTag(part)) continue;
    if (typeof part === "number") path += `[${part}]`;
    else path += path ? `.${part}` : String(part);
  }
  return path;
}

/** The 422 entries worth showing: a union branch's "not a string" is noise beside the rest. */
function entriesOf(error) {
  const all = error.status === 422 && Array.isArray(error.detail) ? error.detail : [];
  const useful = all.filter((e) => !TYPE_TAGS.has((e.loc || []).at(-1)));
  return useful.length ? useful : all;
}

function fieldFor(form, path) {
  let candidate = path;
  while (candidate) {
    const field = form.querySelector(`[data-loc="${CSS.escape(candidate)}"]`);
    if (field && !field.closest("[hidden]")) return field;
    const cut = Math.max(candidate.lastIndexOf("."), candidate.lastIndexOf("["));
    candidate = cut > 0 ? candidate.slice(0, cut) : "";
  }
  return null;
}

export function clearErrors(form) {
  for (const el of form.querySelectorAll(".field-error")) el.textContent = "";
  for (const el of form.querySelectorAll("[aria-invalid]")) el.removeAttribute("aria-invalid");
  for (const el of form.querySelectorAll(".invalid")) el.classList.remove("invalid");
  const line = form.querySelector(".form-message");
  if (line) {
    line.textContent = "";
    line.classList.remove("good"); // a success said before (console.js: queued)
  }
}

/** Show an ApiError on the form: each 422 entry beside its field, anything else on the line;
 * the first marked field takes the focus unless `focus` is false (a check while typing). */
export function showError(form, error, { focus = true } = {}) {
  const line = form.querySelector(".form-message");
  const entries = entriesOf(error);
  let placed = 0;
  for (const entry of entries) {
    const field = fieldFor(form, locPath(entry.loc));
    if (!field) continue;
    const out = field.querySelector(":scope > .field-error");
    out.textContent = out.textContent ? `${out.textContent}; ${entry.msg}` : entry.msg;
    field.classList.add("invalid");
    for (const input of field.querySelectorAll("input, select"))
      input.setAttribute("aria-invalid", "true");
    placed += 1;
  }
  if (line) {
    line.textContent =
      placed && placed === entries.length
        ? "The server refused this: see the marked field."
        : error.message;
  }
  const first = form.querySelector(".invalid input, .invalid select");
  if (first && focus) first.focus();
}
