// The setup form's fieldsets beside the stops: the run's clock, the blending of the brakes, the
// custom plan's name. Each draws from the form's state (setup-state.js) and carries the locs of
// the POST /runs fields it sets.

import { h } from "./dom.js";
import { numberField, selectField, textField } from "./fields.js";

/** The run's clock (issue 11): lockstep on the twin, so that a stall of this computer pauses
 * the run instead of failing it and the same seed gives the same numbers; a hardware bench
 * offers only its own clock. */
export function clockFields(bench, state) {
  const clocks = (bench && bench.clocks) || ["realtime"];
  const lockstep = state.clock === "lockstep";
  const names = {
    lockstep: "lockstep (the twin steps with the loop)",
    realtime: "realtime (the bench's own clock)",
  };
  return h(
    "fieldset",
    { class: "row clock" },
    h("legend", null, "Clock"),
    selectField({
      label: "Clock",
      loc: "clock",
      name: "clock",
      options: clocks.map((c) => [c, names[c]]),
      value: state.clock,
    }),
    selectField({
      label: "Pace",
      loc: "pace",
      name: "pace",
      disabled: !lockstep,
      options: [
        ["realtime", "real time"],
        ["max", "as fast as the link allows"],
      ],
      value: state.pace,
    }),
    numberField({
      label: "Noise seed",
      loc: "seed",
      name: "seed",
      value: state.seed,
      range: [0, 4294967295],
      step: 1,
      disabled: !lockstep,
    }),
    selectField({
      label: "Twin's hardware",
      loc: "twin_truth",
      name: "twin_truth",
      disabled: !lockstep,
      options: [
        ["default", "as built (within its tolerances)"],
        ["nominal", "nominal (exactly the models)"],
      ],
      value: state.twin_truth,
    }),
    textField({
      label: "Twin deviations",
      loc: "twin_set",
      name: "twin_set",
      disabled: !lockstep,
      value: state.twin_set,
      hint: "NAME=VALUE, … e.g. brake_mu_scale=1.1 (issue 13's defects)",
    }),
  );
}

export function planNameField(planName) {
  return h(
    "div",
    { class: "field", dataset: { loc: "plan.name" } },
    h("label", { for: "plan-name" }, "Plan name"),
    h("input", { id: "plan-name", name: "plan_name", value: planName, maxlength: 64 }),
    h("span", { class: "hint" }, "letters, digits, space . _ -"),
    h("span", { class: "field-error", "aria-live": "polite" }),
  );
}

/** The blending of the two brakes by the emulated wheel's speed; `untilRange` is a brake
 * step's until_rpm range (a spindle speed, 0 to the loading motor's limit). */
export function blendingFields(state, untilRange) {
  return h(
    "fieldset",
    { class: "row", dataset: { loc: "blending" } },
    h(
      "legend",
      null,
      "Blending by the emulated wheel's speed (paper Section 5.3, Fig. 27): the retarder alone above the upper speed, both brakes between, the mechanical brake alone below the lower",
    ),
    numberField({
      label: "Retarder alone above",
      loc: "blending.retarder_only_above_rpm",
      name: "retarder_only_above_rpm",
      value: state.blending.retarder_only_above_rpm,
      unit: "rpm (spindle)",
      range: untilRange,
    }),
    numberField({
      label: "Mechanical brake alone below",
      loc: "blending.mechanical_only_below_rpm",
      name: "mechanical_only_below_rpm",
      value: state.blending.mechanical_only_below_rpm,
      unit: "rpm (spindle)",
      range: untilRange,
    }),
    h("span", { class: "field-error", "aria-live": "polite" }),
  );
}
