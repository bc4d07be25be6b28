// The test setup form: the paper's plan (pick its stops), custom stops on any road or a plan
// saved in the plan editor (#/plans); the bench, the vehicle parameter set, the controller. Its
// fields are drawn from a state object (setup-state.js) and write back to it as they change; the
// body of POST /runs is the state's.

import { roadKind } from "./constants.js";
import { h, replace } from "./dom.js";
import { numberField, numberIn, selectField } from "./fields.js";
import { blendingFields, clockFields, planNameField } from "./setup-sections.js";
import { clockOf, initialState, newStop, runBody } from "./setup-state.js";
import { stopCard } from "./setup-stop.js";

/** How each field of the form (by name) writes its value into the state. */
const BINDINGS = {
  source: (state, input) => (state.source = input.value),
  saved_plan: (state, input) => (state.savedPlan = input.value || null),
  stop: (state, input) => {
    const n = Number(input.value);
    const others = state.paperStops.filter((k) => k !== n);
    state.paperStops = input.checked ? [...others, n] : others;
  },
  plan_name: (state, input) => (state.planName = input.value),
  bench_id: (state, input) => (state.bench_id = Number(input.value)),
  vehicle_id: (state, input) => (state.vehicle_id = Number(input.value)),
  variant: (state, input) => (state.variant = input.value),
  period_s: (state, input) => (state.period_s = numberIn(input)),
  retarder_only_above_rpm: (state, input) =>
    (state.blending.retarder_only_above_rpm = numberIn(input)),
  mechanical_only_below_rpm: (state, input) =>
    (state.blending.mechanical_only_below_rpm = numberIn(input)),
  clock: (state, input) => (state.clock = input.value),
  pace: (state, input) => (state.pace = input.value),
  seed: (state, input) => (state.seed = numberIn(input)),
  twin_truth: (state, input) => (state.twin_truth = input.value),
  twin_set: (state, input) => (state.twin_set = input.value),
};

/**
 * The paper plan's stops as [number, label] from its stored body.
 * @returns {Array<[number, string]>}
 */
function paperStops(plan) {
  /** @type {Array<[number, string]>} */
  const stops = [];
  let speed = null;
  for (const step of plan.body.steps) {
    if (step.kind === "spin_up") speed = step.speed_rpm;
    if (step.kind === "brake") {
      stops.push([
        stops.length + 1,
        `Stop ${stops.length + 1}: ${roadKind(step.road)}, ${step.pressure_mpa} MPa, ${speed} → ${step.until_rpm} rpm`,
      ]);
    }
  }
  return stops;
}

/**
 * The form; `body()` gives the POST /runs body (without dry_run) from what is entered.
 * @param {any} catalog the server's lists: {benches, vehicles, plans, roads}
 * @param {import("./constants.js").Constants} constants
 * @param {string | null} saved a saved plan to start from (its name), or null
 */
export function setupForm({ benches, vehicles, plans, roads }, constants, saved = null) {
  const paper = plans.find((p) => p.name === "paper");
  const state = initialState({
    benches,
    vehicles,
    presets: roads.presets,
    blending: constants.blending,
    saved,
  });
  const { stepRanges } = constants;
  const stops = state.stops;
  const stopList = h("div", { class: "stops" });
  const drawStops = () =>
    replace(
      stopList,
      stops.map((_, k) =>
        stopCard(
          stops,
          k,
          roads,
          stepRanges,
          stops.length > 1
            ? () => {
                stops.splice(k, 1);
                drawStops();
              }
            : null,
        ),
      ),
    );
  drawStops();

  const source = (value, label, checked) =>
    h(
      "label",
      { class: "choice" },
      h("input", { type: "radio", name: "source", value, checked }),
      label,
    );
  const paperPanel = h(
    "fieldset",
    { class: "paper-stops", dataset: { loc: "stops" } },
    h("legend", null, "Stops of the paper's plan (Section 5.3: 1500 rpm → 0 on each Table 2 road)"),
    paper
      ? paperStops(paper).map(([n, label]) =>
          h(
            "label",
            { class: "choice" },
            h("input", {
              type: "checkbox",
              name: "stop",
              value: n,
              checked: state.paperStops.includes(n),
            }),
            label,
          ),
        )
      : h("p", null, "The built-in plan is missing."),
    h("span", { class: "field-error", "aria-live": "polite" }),
  );
  const savedPlan = selectField({
    label: "Saved plan",
    loc: "plan",
    name: "saved_plan",
    options: plans
      .filter((p) => !p.builtin)
      .map((p) => [p.name, `${p.name} (version ${p.version}, ${p.stops} stops)`]),
    value: state.savedPlan,
  });
  const savedPanel = h("div", { class: "saved-plan row" }, savedPlan);
  const customPanel = h(
    "div",
    { class: "custom", hidden: true, dataset: { loc: "plan" } },
    planNameField(state.planName),
    stopList,
    h(
      "button",
      {
        type: "button",
        class: "secondary",
        onclick: () => {
          stops.push(newStop(roads.presets));
          drawStops();
        },
      },
      "Add a stop",
    ),
    h("span", { class: "field-error", "aria-live": "polite" }),
  );
  const form = h(
    "form",
    { class: "setup", novalidate: true, "aria-label": "Test setup" },
    h(
      "div",
      { class: "row" },
      source("paper", "The paper's plan (built in)", state.source === "paper"),
      source("custom", "Custom stops", false),
      source("saved", "A saved plan", state.source === "saved"),
    ),
    paperPanel,
    customPanel,
    savedPanel,
    h(
      "div",
      { class: "row" },
      selectField({
        label: "Bench",
        loc: "bench_id",
        name: "bench_id",
        options: benches.map((b) => [b.id, b.name]),
        value: state.bench_id,
      }),
      selectField({
        label: "Vehicle parameter set",
        loc: "vehicle_id",
        name: "vehicle_id",
        options: vehicles.map((v) => [
          v.id,
          `${v.name} v${v.version}${Object.keys(v.parameters).length ? "" : " (Table 1)"}`,
        ]),
        value: state.vehicle_id,
      }),
      selectField({
        label: "Load-simulation controller",
        loc: "variant",
        name: "variant",
        options: [
          ["a", "a"],
          ["b", "b"],
          ["c", "c"],
          ["d", "d (the paper's)"],
        ],
        value: state.variant,
      }),
      numberField({
        label: "Control period",
        loc: "period_s",
        name: "period_s",
        value: state.period_s,
        unit: "s",
        range: [0.0001, 0.01],
        step: 0.0001,
      }),
    ),
    clockFields(benches[0], state),
    blendingFields(state, stepRanges.until_rpm),
  );
  const write = (event) => {
    const input = /** @type {HTMLInputElement} */ (event.target);
    const bind = BINDINGS[input.name];
    if (!bind || input.closest(".stop")) return; // a stop's card writes its own stop
    bind(state, input);
    if (input.name === "bench_id") {
      Object.assign(state, clockOf(benches.find((b) => b.id === state.bench_id)));
    }
    if (input.name === "bench_id" || input.name === "clock") {
      const bench = benches.find((b) => b.id === state.bench_id);
      form.querySelector(".clock").replaceWith(clockFields(bench, state));
    }
    if (input.name === "source" && state.source === "saved") {
      BINDINGS.saved_plan(state, savedPlan.querySelector("select")); // the plan shown
    }
    show();
  };
  const show = () => {
    paperPanel.hidden = state.source !== "paper";
    customPanel.hidden = state.source !== "custom";
    savedPanel.hidden = state.source !== "saved";
  };
  show();
  form.addEventListener("input", write);
  form.addEventListener("change", write);
  const body = () => runBody(state);
  return { form, body };
}
