// One step of the plan editor: its kind and that kind's fields (the keys and a new step's values
// are the server's, Constants.stepDefaults; the ranges too), a brake step's road, and the
// buttons that move, duplicate and delete it. Each field carries the loc the server's 422 gives
// it ("steps[2].pressure_mpa"), so its message lands beside it.

import { h } from "./dom.js";
import { numberField, numberIn, selectField } from "./fields.js";
import { roadBody, roadFields, roadView } from "./road-fields.js";

const KINDS = [
  ["spin_up", "Spin up"],
  ["brake", "Brake"],
  ["wait", "Wait"],
];
/** The dashboard's labels and units of the step fields (worker/plan.py names them). */
const LABELS = {
  speed_rpm: ["Speed", "rpm (spindle)"],
  tolerance_rpm: ["Within", "rpm"],
  settle_s: ["Settled for", "s"],
  pressure_mpa: ["Brake pressure", "MPa"],
  until_rpm: ["Brake until", "rpm"],
  duration_s: ["Duration", "s"],
  hold_pressure_mpa: ["Holding pressure", "MPa"],
  timeout_s: ["Time-out", "s"],
};

/** A plan body's step as the editor holds it: a brake step's road as road-fields' flat road. */
export function stepState(body, presets) {
  return body.kind === "brake" ? { ...body, road: roadView(body.road, presets) } : { ...body };
}

/** The plan body's step of an editor's step. */
export function stepBody(step) {
  return step.kind === "brake" ? { ...step, road: roadBody(step.road) } : { ...step };
}

function button(label, name, onclick, disabled) {
  return h(
    "button",
    { type: "button", class: "secondary small", "aria-label": name, onclick, disabled },
    label,
  );
}

/**
 * Step `index` of `steps`, which it edits in place; `redraw()` after a change of the list (or of
 * a step's kind); `disabled`: read only.
 * @param {any[]} steps
 * @param {number} index
 * @param {{roads: any, constants: import("./constants.js").Constants, disabled: boolean, redraw: () => void}} context
 */
export function stepCard(steps, index, { roads, constants, disabled, redraw }) {
  const step = steps[index];
  const n = index + 1;
  const loc = `steps[${index}]`;
  const edit = (change) => () => {
    change();
    redraw();
  };
  const move = (to) => edit(() => steps.splice(to, 0, ...steps.splice(index, 1)));
  const fields = Object.keys(constants.stepDefaults[step.kind])
    .filter((key) => key !== "kind" && key !== "road")
    .map((key) =>
      numberField({
        label: LABELS[key][0],
        loc: `${loc}.${key}`,
        name: key,
        value: step[key],
        unit: LABELS[key][1],
        range: constants.stepRanges[key],
        disabled,
      }),
    );
  const card = h(
    "fieldset",
    { class: "plan-step", dataset: { step: n, loc } },
    h("legend", null, `Step ${n}`),
    h(
      "div",
      { class: "row" },
      selectField({
        label: "Kind",
        loc: `${loc}.kind`,
        name: "kind",
        options: KINDS,
        value: step.kind,
        disabled,
      }),
      fields,
    ),
    step.kind === "brake" ? roadFields(step.road, roads, `${loc}.road`, disabled) : null,
    h(
      "div",
      { class: "actions", hidden: disabled },
      button("↑", `Move step ${n} up`, move(index - 1), index === 0),
      button("↓", `Move step ${n} down`, move(index + 1), index === steps.length - 1),
      button(
        "Duplicate",
        `Duplicate step ${n}`,
        edit(() => steps.splice(index + 1, 0, structuredClone(step))),
      ),
      button(
        "Delete",
        `Delete step ${n}`,
        edit(() => steps.splice(index, 1)),
      ),
    ),
    h("span", { class: "field-error", "aria-live": "polite" }),
  );
  card.addEventListener("input", (event) => {
    const input = /** @type {HTMLInputElement} */ (event.target);
    if (input.name === "kind") {
      steps[index] = stepState(constants.stepDefaults[input.value], roads.presets);
      redraw();
    } else if (input.name in LABELS) {
      step[input.name] = numberIn(input);
    }
  });
  return card;
}
