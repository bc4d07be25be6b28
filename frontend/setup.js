// The test setup form: the paper's plan (pick its stops) or custom stops on any road, the bench,
// the vehicle parameter set, the controller. Its fields are drawn from a state object
// (setup-state.js) and write back to it as they change; the body of POST /runs is the state's.

import { BLENDING, STEP_RANGES, roadKind } from "./constants.js";
import { h, replace } from "./dom.js";
import { numberField, selectField, textField } from "./fields.js";
import { roadDiagram } from "./road-diagram.js";
import { clockOf, initialState, newStop, runBody, stopLocs } from "./setup-state.js";

const numberIn = (input) => (input.value === "" ? null : Number(input.value));
/** How each field of the form (by name) writes its value into the state. */
const BINDINGS = {
  source: (state, input) => (state.source = input.value),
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
const STOP_FIELDS = ["phi1", "phi2", "alpha", "beta", "speed", "pressure", "until"];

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

function presetOptions(roads) {
  return [
    ...Object.keys(roads.presets).map((name) => [name, `${name} (Table 2)`]),
    ["custom", "custom road"],
  ];
}

/** One custom stop's card; its fields carry the locs of its plan steps (`stopLocs`), and write
 * into `stops[index]`. */
function stopCard(stops, index, roads, onRemove) {
  const stop = stops[index];
  const { spin, brake } = stopLocs(stops, index);
  const [phiLow, phiHigh] = roads.ranges.phi;
  const diagram = h("div", { class: "diagram" });
  const card = h(
    "fieldset",
    { class: "stop", dataset: { stop: index + 1 } },
    h("legend", null, `Stop ${index + 1}`),
    h(
      "div",
      { class: "row" },
      selectField({
        label: "Road",
        loc: `${brake}.road`,
        name: "preset",
        options: presetOptions(roads),
        value: stop.preset,
      }),
    ),
    h(
      "div",
      { class: "row", dataset: { loc: `${brake}.road.phi` } },
      numberField({
        label: "φ1 (left, low)",
        name: "phi1",
        value: stop.phi1,
        range: [phiLow, phiHigh],
        step: 0.01,
      }),
      numberField({
        label: "φ2 (right, high)",
        name: "phi2",
        value: stop.phi2,
        range: [phiLow, phiHigh],
        step: 0.01,
      }),
      h("span", { class: "field-error pair-error", "aria-live": "polite" }),
    ),
    h(
      "div",
      { class: "row" },
      numberField({
        label: "α longitudinal slope",
        loc: `${brake}.road.alpha_deg`,
        name: "alpha",
        value: stop.alpha,
        unit: "°, > 0 uphill",
        range: roads.ranges.alpha_deg,
      }),
      numberField({
        label: "β lateral slope",
        loc: `${brake}.road.beta_deg`,
        name: "beta",
        value: stop.beta,
        unit: "°, > 0 left side lower",
        range: roads.ranges.beta_deg,
      }),
    ),
    h(
      "div",
      { class: "row" },
      numberField({
        label: "Initial speed",
        loc: `${spin}.speed_rpm`,
        name: "speed",
        value: stop.speed,
        unit: "rpm (spindle)",
        range: STEP_RANGES.speed_rpm,
      }),
      numberField({
        label: "Brake pressure",
        loc: `${brake}.pressure_mpa`,
        name: "pressure",
        value: stop.pressure,
        unit: "MPa",
        range: STEP_RANGES.pressure_mpa,
        step: 0.1,
      }),
      numberField({
        label: "Brake until",
        loc: `${brake}.until_rpm`,
        name: "until",
        value: stop.until,
        unit: "rpm",
        range: STEP_RANGES.until_rpm,
      }),
    ),
    diagram,
    onRemove
      ? h(
          "button",
          { type: "button", class: "secondary", onclick: onRemove },
          `Remove stop ${index + 1}`,
        )
      : null,
  );
  /** @type {(name: string) => HTMLInputElement} */
  const field = (name) => card.querySelector(`[name="${name}"]`);
  const draw = () =>
    replace(
      diagram,
      roadDiagram({ phi: [stop.phi1, stop.phi2], alpha_deg: stop.alpha, beta_deg: stop.beta }),
    );
  card.addEventListener("input", (event) => {
    const input = /** @type {HTMLInputElement} */ (event.target);
    if (input.name === "preset") {
      stop.preset = input.value;
      const preset = roads.presets[input.value];
      if (preset) {
        Object.assign(stop, {
          phi1: preset.phi[0],
          phi2: preset.phi[1],
          alpha: preset.alpha_deg,
          beta: preset.beta_deg,
        });
        for (const name of ["phi1", "phi2", "alpha", "beta"]) field(name).value = stop[name];
      }
    } else if (STOP_FIELDS.includes(input.name)) {
      stop[input.name] = numberIn(input);
      if (["phi1", "phi2", "alpha", "beta"].includes(input.name)) {
        stop.preset = "custom";
        field("preset").value = "custom";
      }
    }
    draw();
  });
  draw();
  return card;
}

/** The form; `body()` gives the POST /runs body (without dry_run) from what is entered. */
export function setupForm({ benches, vehicles, plans, roads }) {
  const paper = plans.find((p) => p.name === "paper");
  const state = initialState({ benches, vehicles, presets: roads.presets, blending: BLENDING });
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
      source("paper", "The paper's plan (built in)", true),
      source("custom", "Custom stops", false),
    ),
    paperPanel,
    customPanel,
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
    h(
      "fieldset",
      { class: "row", dataset: { loc: "blending" } },
      h(
        "legend",
        null,
        "Blending by the emulated wheel's speed (paper Section 5.3, Fig. 27): the retarder alone above the upper speed, both brakes between, the mechanical brake alone below the lower",
      ),
      // a spindle speed, 0 to the loading motor's limit: the range of a brake step's until_rpm
      numberField({
        label: "Retarder alone above",
        loc: "blending.retarder_only_above_rpm",
        name: "retarder_only_above_rpm",
        value: state.blending.retarder_only_above_rpm,
        unit: "rpm (spindle)",
        range: STEP_RANGES.until_rpm,
      }),
      numberField({
        label: "Mechanical brake alone below",
        loc: "blending.mechanical_only_below_rpm",
        name: "mechanical_only_below_rpm",
        value: state.blending.mechanical_only_below_rpm,
        unit: "rpm (spindle)",
        range: STEP_RANGES.until_rpm,
      }),
      h("span", { class: "field-error", "aria-live": "polite" }),
    ),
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
    paperPanel.hidden = state.source === "custom";
    customPanel.hidden = state.source !== "custom";
  };
  form.addEventListener("input", write);
  form.addEventListener("change", write);
  const body = () => runBody(state);
  return { form, body };
}

/** The run's clock (issue 11): lockstep on the twin, so that a stall of this computer pauses
 * the run instead of failing it and the same seed gives the same numbers; a hardware bench
 * offers only its own clock. */
function clockFields(bench, state) {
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

function planNameField(planName) {
  return h(
    "div",
    { class: "field", dataset: { loc: "plan.name" } },
    h("label", { for: "plan-name" }, "Plan name"),
    h("input", { id: "plan-name", name: "plan_name", value: planName, maxlength: 64 }),
    h("span", { class: "hint" }, "letters, digits, space . _ -"),
    h("span", { class: "field-error", "aria-live": "polite" }),
  );
}
