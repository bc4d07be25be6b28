// The plan editor: a plan's name and steps (plan-step.js), checked by the server as they change
// (POST /plans/validate: worker/plan.py's own rules, each step's fault beside its field), a
// dry-run preview of the unsaved plan (dryrun.js: its predicted torques and limit hits), and
// Save, which makes the plan's next version. A built-in plan opens read only; its copy under
// another name is editable.

import { api } from "./api.js";
import { h, replace } from "./dom.js";
import { dryRun } from "./dryrun.js";
import { textField } from "./fields.js";
import { count } from "./format.js";
import { clearErrors, showError } from "./form-errors.js";
import { stepBody, stepCard, stepState } from "./plan-step.js";

const CHECK_AFTER_MS = 400; // of quiet typing

/**
 * The server's check of the plan as entered (POST /plans/validate), its faults beside their
 * fields in `form`: `now({focus})` resolves true when the plan would save, `soon()` checks after
 * a pause in typing, `cancel()` drops a pending one; only the newest answer is shown.
 */
function serverCheck(form, planBody, alive) {
  let serial = 0;
  let timer = null;
  const now = async ({ focus }) => {
    serial += 1;
    const mine = serial;
    try {
      const checked = await api("/plans/validate", { method: "POST", body: planBody() });
      if (mine !== serial) return false;
      clearErrors(form);
      const message = form.querySelector(".form-message");
      message.classList.add("good");
      message.textContent = `Checked by the server: ${count(checked.steps, "step")}, ${count(checked.stops, "stop")}.`;
      return true;
    } catch (error) {
      if (mine === serial) {
        clearErrors(form);
        showError(form, error, { focus });
      }
      return false;
    }
  };
  const cancel = () => clearTimeout(timer);
  const soon = () => {
    cancel();
    timer = setTimeout(() => alive() && now({ focus: false }), CHECK_AFTER_MS);
  };
  return { now, soon, cancel };
}

/**
 * The editor of plan `body` ({name, steps}) in a form; `onSaved(out)` after each save.
 * @param {{name: string, steps: object[]}} body
 * @param {{readOnly: boolean, roads: any, me: any, alive: () => boolean, constants: import("./constants.js").Constants, onSaved: (out: any) => void, onCopy: () => void}} context
 */
export function planEditor(body, context) {
  const { readOnly, roads, me, alive, constants, onSaved, onCopy } = context;
  const may = (right) => me.rights.includes(right);
  const disabled = readOnly || !may("configure");
  const state = { name: body.name, steps: body.steps.map((s) => stepState(s, roads.presets)) };
  const planBody = () => ({ name: state.name, steps: state.steps.map(stepBody) });
  const form = h("form", { class: "plan-editor", novalidate: true, "aria-label": "Plan editor" });
  const check = serverCheck(form, planBody, alive);
  const changed = () => disabled || check.soon();

  const stepList = h("div", { class: "plan-steps", dataset: { loc: "steps" } });
  const preview = h("section", { class: "card dry-run", "aria-live": "polite", hidden: true });
  const redraw = () => {
    replace(
      stepList,
      state.steps.map((_, k) => stepCard(state.steps, k, { roads, constants, disabled, redraw })),
      h("span", { class: "field-error", "aria-live": "polite" }),
    );
    changed();
  };

  const busy = async (work) => {
    check.cancel();
    for (const b of form.querySelectorAll("button.action")) b.disabled = true;
    try {
      if (await check.now({ focus: true })) await work();
    } catch (error) {
      showError(form, error);
    } finally {
      for (const b of form.querySelectorAll("button.action")) b.disabled = false;
    }
  };
  const save = () =>
    busy(async () => {
      const out = await api(`/plans/${encodeURIComponent(state.name)}`, {
        method: "PUT",
        body: planBody(),
      });
      const message = form.querySelector(".form-message");
      message.classList.add("good");
      message.textContent = `Saved: ${out.name} version ${out.version}.`;
      onSaved(out);
    });
  const previewIt = () =>
    busy(async () => {
      preview.hidden = false;
      try {
        await dryRun({ plan: planBody() }, preview, { alive, constants });
      } catch (error) {
        preview.hidden = true; // refused: the reason is the form's message, not "creating…"
        throw error;
      }
    });

  const addStep = () => {
    state.steps.push(stepState(constants.stepDefaults.spin_up, roads.presets));
    redraw();
  };
  const action = (label, onclick, className = "secondary") =>
    h("button", { type: "button", class: `action ${className}`, onclick }, label);
  form.append(
    textField({
      label: "Plan name",
      loc: "name",
      name: "name",
      value: state.name,
      hint: "saving under a new name makes a new plan",
      disabled,
    }),
    stepList,
    h(
      "div",
      { class: "actions" },
      disabled
        ? null
        : h("button", { type: "button", class: "secondary", onclick: addStep }, "Add step"),
      may("launch") ? action("Preview (dry run)", previewIt) : null,
      disabled ? null : action("Save", save, "primary"),
      readOnly && may("configure") ? action("Make an editable copy", onCopy) : null,
    ),
    h("p", { class: "form-message", role: "alert" }),
  );
  form.addEventListener("submit", (event) => event.preventDefault());
  form.addEventListener("input", (event) => {
    const input = /** @type {HTMLInputElement} */ (event.target);
    if (input.name === "name") state.name = input.value;
    changed();
  });
  redraw();
  return [form, preview];
}
