// #/console (#/console?plan=NAME: set up with that saved plan): bench status and the run queue
// for everyone; for those who may launch, the test setup, its dry run, launch and queue; the
// bench's limits (editable by an admin).

import { api } from "./api.js";
import { benchStatus } from "./bench-status.js";
import { h, replace } from "./dom.js";
import { dryRun } from "./dryrun.js";
import { textField } from "./fields.js";
import { clearErrors, showError } from "./form-errors.js";
import { limitsSection } from "./limits.js";
import { queueSection } from "./queue.js";
import { go } from "./router.js";
import { setupForm } from "./setup.js";

/** POST the run, then `start(run)`; resolves to what `start` gives, or null (the form says
 * why, and `onRefused(error)` hears it). A run the server refused to start (4xx) is deleted, so
 * that the run list holds no runs that never ran; any other failure (no answer, 5xx) leaves it:
 * the bench may be turning. */
async function created(form, body, start, verb, onRefused = (_error) => {}) {
  const run = await api("/runs", { method: "POST", body });
  try {
    return await start(run);
  } catch (error) {
    if (error.status >= 400 && error.status < 500) {
      await api(`/runs/${run.id}`, { method: "DELETE" }).catch(() => null);
    }
    const message = form.querySelector(".form-message");
    replace(message, `Not ${verb}: ${error.message}`, ...refusalLinks(error, run));
    onRefused(error);
    return null;
  }
}

/** Where a refusal is cleared, when it is not on this page: a critical alarm nobody has
 * acknowledged (409 code "alarm") opens the bench's unacknowledged critical alarms. A latched
 * e-stop needs no link: its reset panel is on every page (estop-latch.js). */
function refusalLinks(error, run) {
  if (error.code !== "alarm") return [];
  const query = `bench_id=${run.bench_id}&ack=unacknowledged&level=critical`;
  return [" ", h("a", { href: `#/alarms?${query}` }, "Acknowledge its alarms")];
}

/** An admin's launch despite an overdue sensor (POST /runs/{id}/launch with a reason,
 * audited): its field appears once a launch was refused for that. */
function overrideField(mayOverride) {
  const field = textField({
    label: "Launch despite the overdue calibration: reason (admin)",
    loc: "calibration_override",
    name: "calibration_override",
    hint: "kept in the audit log and the run's settings",
  });
  field.hidden = true;
  const input = /** @type {HTMLInputElement} */ (field.querySelector("input"));
  return {
    field,
    reason: () => (field.hidden || !input.value ? undefined : input.value),
    refused: (error) => {
      if (mayOverride && error.code === "calibration_overdue") field.hidden = false;
    },
  };
}

async function launch(form, body, override) {
  const reason = override.reason();
  const start = (run) =>
    api(`/runs/${run.id}/launch`, {
      method: "POST",
      body: reason ? { calibration_override: reason } : undefined,
    });
  const run = await created(form, body, start, "launched", override.refused);
  if (run) go(`/live/${run.id}`);
}

/** Queue the run (for any bench of its kind if ticked); the queue panel shows it at once. */
async function enqueue(form, body, refreshQueue) {
  const any_bench = form.querySelector("input[name=any_bench]").checked;
  const start = (run) => api("/queue", { method: "POST", body: { run_id: run.id, any_bench } });
  const entry = await created(form, body, start, "queued");
  if (entry) {
    const where = entry.bench_name ?? `any ${entry.kind} bench`;
    const message = form.querySelector(".form-message");
    message.classList.add("good");
    message.textContent = `Queued: run ${entry.run_id}, place ${entry.position}, for ${where}.`;
    refreshQueue();
  }
}

function setupSection(catalog, { alive, constants, query, me }, refreshQueue) {
  const { form, body } = setupForm(catalog, constants, query.get("plan"));
  const override = overrideField(me.rights.includes("admin"));
  const result = h("section", { class: "card dry-run", "aria-live": "polite" });
  result.hidden = true;
  const act = (what) => async () => {
    clearErrors(form);
    for (const b of form.querySelectorAll("button.action")) b.disabled = true;
    try {
      if (what === "dry") {
        result.hidden = false;
        await dryRun(body(), result, { alive, constants });
      } else if (what === "queue") {
        await enqueue(form, body(), refreshQueue);
      } else {
        await launch(form, body(), override);
      }
    } catch (error) {
      if (what === "dry") result.hidden = true;
      showError(form, error);
    } finally {
      for (const b of form.querySelectorAll("button.action")) b.disabled = false;
    }
  };
  form.append(
    h(
      "div",
      { class: "actions" },
      h("button", { type: "button", class: "action secondary", onclick: act("dry") }, "Dry run"),
      h("button", { type: "button", class: "action primary", onclick: act("launch") }, "Launch"),
      h("button", { type: "button", class: "action secondary", onclick: act("queue") }, "Queue"),
      h(
        "label",
        { class: "choice" },
        h("input", { type: "checkbox", name: "any_bench" }),
        "queue for any bench of this kind",
      ),
    ),
    override.field,
    h("p", { class: "form-message", role: "alert" }),
  );
  form.addEventListener("submit", (event) => event.preventDefault());
  return [h("section", { class: "card setup-card" }, h("h2", null, "Test setup"), form), result];
}

export async function consoleView(root, context) {
  const { me, onLeave } = context;
  const [status, stopStatus] = benchStatus();
  const [queue, refreshQueue, stopQueue] = queueSection(me);
  onLeave(stopStatus);
  onLeave(stopQueue);
  const main = h(
    "div",
    { class: "console-main" },
    h("p", { class: "muted" }, "Loading the setup…"),
  );
  const side = h("div", { class: "console-side" }, status);
  replace(root, h("h1", null, "Console"), h("div", { class: "console" }, side, main));
  const may = (right) => me.rights.includes(right);
  const [benches, vehicles, plans, roads] = await Promise.all(
    may("launch")
      ? ["/benches", "/vehicles", "/plans", "/roads"].map((p) => api(p))
      : [api("/benches")],
  );
  side.append(...benches.map((b) => limitsSection(b, may("admin"))));
  if (may("launch")) {
    replace(
      main,
      ...setupSection({ benches, vehicles, plans, roads }, context, refreshQueue),
      queue,
    );
  } else {
    replace(
      main,
      h(
        "section",
        { class: "card" },
        h("h2", null, "Runs"),
        h(
          "p",
          null,
          `Your role (${me.role}) reads runs and reports; setting up and launching tests is for technicians.`,
        ),
        h("p", null, h("a", { href: "#/runs" }, "Find a run and its report")),
      ),
      queue,
    );
  }
}
