// The test setup form: the paper's plan (pick its stops) or custom stops on any road, the bench,
// the vehicle parameter set, the controller; the body of POST /runs from it.

import { BLENDING, STEP_RANGES, roadKind } from "./constants.js";
import { h, replace } from "./dom.js";
import { numberField, numberOf, selectField, textField } from "./fields.js";
import { roadDiagram } from "./road-diagram.js";

const WAIT_S = 0.5; // the pause after each custom stop, as in the paper plan

/** The paper plan's stops as [number, label] from its stored body. */
function paperStops(plan) {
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

/** One custom stop's card; its fields carry the locs of its three plan steps. */
function stopCard(index, stop, roads, onRemove) {
  const spin = `plan.steps[${3 * index}]`;
  const brake = `plan.steps[${3 * index + 1}]`;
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
  const value = (name) => numberOf(card, name);
  const draw = () =>
    replace(
      diagram,
      roadDiagram({
        phi: [value("phi1"), value("phi2")],
        alpha_deg: value("alpha"),
        beta_deg: value("beta"),
      }),
    );
  card.addEventListener("input", (event) => {
    const name = event.target.name;
    if (name === "preset") {
      const preset = roads.presets[event.target.value];
      if (preset) {
        card.querySelector('[name="phi1"]').value = preset.phi[0];
        card.querySelector('[name="phi2"]').value = preset.phi[1];
        card.querySelector('[name="alpha"]').value = preset.alpha_deg;
        card.querySelector('[name="beta"]').value = preset.beta_deg;
      }
    } else if (["phi1", "phi2", "alpha", "beta"].includes(name)) {
      card.querySelector('[name="preset"]').value = "custom";
    }
    Object.assign(stop, {
      preset: card.querySelector('[name="preset"]').value,
      ...Object.fromEntries(
        ["phi1", "phi2", "alpha", "beta", "speed", "pressure", "until"].map((n) => [n, value(n)]),
      ),
    });
    draw();
  });
  draw();
  return card;
}

function newStop(roads) {
  const road = roads.presets.horizontal;
  return {
    preset: "horizontal",
    phi1: road.phi[0],
    phi2: road.phi[1],
    alpha: road.alpha_deg,
    beta: road.beta_deg,
    speed: 1500,
    pressure: 1,
    until: 0,
  };
}

/** The form; `body()` gives the POST /runs body (without dry_run) from what is entered. */
export function setupForm({ benches, vehicles, plans, roads }) {
  const paper = plans.find((p) => p.name === "paper");
  const stops = [newStop(roads)];
  const stopList = h("div", { class: "stops" });
  const drawStops = () =>
    replace(
      stopList,
      stops.map((stop, k) =>
        stopCard(
          k,
          stop,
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
            h("input", { type: "checkbox", name: "stop", value: n, checked: n === 1 }),
            label,
          ),
        )
      : h("p", null, "The built-in plan is missing."),
    h("span", { class: "field-error", "aria-live": "polite" }),
  );
  const customPanel = h(
    "div",
    { class: "custom", hidden: true, dataset: { loc: "plan" } },
    planNameField(),
    stopList,
    h(
      "button",
      {
        type: "button",
        class: "secondary",
        onclick: () => {
          stops.push(newStop(roads));
          drawStops();
        },
      },
      "Add a stop",
    ),
    h("span", { class: "field-error", "aria-live": "polite" }),
  );
  const newest = vehicles.reduce((a, b) => (b.id > a.id ? b : a), vehicles[0] || {});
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
        value: benches[0] && benches[0].id,
      }),
      selectField({
        label: "Vehicle parameter set",
        loc: "vehicle_id",
        name: "vehicle_id",
        options: vehicles.map((v) => [
          v.id,
          `${v.name} v${v.version}${Object.keys(v.parameters).length ? "" : " (Table 1)"}`,
        ]),
        value: newest.id,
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
        value: "d",
      }),
      numberField({
        label: "Control period",
        loc: "period_s",
        name: "period_s",
        value: 0.001,
        unit: "s",
        range: [0.0001, 0.01],
        step: 0.0001,
      }),
    ),
    clockFields(benches[0]),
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
        value: BLENDING.retarder_only_above_rpm,
        unit: "rpm (spindle)",
        range: STEP_RANGES.until_rpm,
      }),
      numberField({
        label: "Mechanical brake alone below",
        loc: "blending.mechanical_only_below_rpm",
        name: "mechanical_only_below_rpm",
        value: BLENDING.mechanical_only_below_rpm,
        unit: "rpm (spindle)",
        range: STEP_RANGES.until_rpm,
      }),
      h("span", { class: "field-error", "aria-live": "polite" }),
    ),
  );
  form.addEventListener("change", (event) => {
    if (event.target.name === "bench_id") {
      const bench = benches.find((b) => String(b.id) === event.target.value);
      form.querySelector(".clock").replaceWith(clockFields(bench));
    }
    if (event.target.name === "clock") {
      form.querySelector('[name="pace"]').disabled = event.target.value !== "lockstep";
      for (const name of ["seed", "twin_truth", "twin_set"]) {
        form.querySelector(`[name="${name}"]`).disabled = event.target.value !== "lockstep";
      }
    }
    if (event.target.name === "source") {
      const custom = event.target.value === "custom";
      paperPanel.hidden = custom;
      customPanel.hidden = !custom;
    }
  });

  function body() {
    const common = {
      bench_id: Number(form.querySelector('[name="bench_id"]').value),
      vehicle_id: Number(form.querySelector('[name="vehicle_id"]').value),
      variant: form.querySelector('[name="variant"]').value,
      period_s: numberOf(form, "period_s"),
      blending: {
        retarder_only_above_rpm: numberOf(form, "retarder_only_above_rpm"),
        mechanical_only_below_rpm: numberOf(form, "mechanical_only_below_rpm"),
      },
      clock: form.querySelector('[name="clock"]').value,
      pace: form.querySelector('[name="pace"]').value,
      seed: numberOf(form, "seed"),
      ...twinOf(form),
    };
    if (form.querySelector('[name="source"]:checked').value === "paper") {
      const chosen = [...form.querySelectorAll('[name="stop"]:checked')].map((c) =>
        Number(c.value),
      );
      return { plan: "paper", stops: chosen, ...common };
    }
    const steps = stops.flatMap((s) => [
      { kind: "spin_up", speed_rpm: s.speed },
      {
        kind: "brake",
        pressure_mpa: s.pressure,
        until_rpm: s.until,
        road: { phi: [s.phi1, s.phi2], alpha_deg: s.alpha, beta_deg: s.beta },
      },
      { kind: "wait", duration_s: WAIT_S },
    ]);
    return { plan: { name: form.querySelector('[name="plan_name"]').value, steps }, ...common };
  }
  return { form, body };
}

/** The run's clock (issue 11): lockstep on the twin, so that a stall of this computer pauses
 * the run instead of failing it and the same seed gives the same numbers; a hardware bench
 * offers only its own clock. */
function clockFields(bench) {
  const clocks = (bench && bench.clocks) || ["realtime"];
  const lockstep = clocks[0] === "lockstep";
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
      value: clocks[0],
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
      value: "realtime",
    }),
    numberField({
      label: "Noise seed",
      loc: "seed",
      name: "seed",
      value: 0,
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
      value: "default",
    }),
    textField({
      label: "Twin deviations",
      loc: "twin_set",
      name: "twin_set",
      disabled: !lockstep,
      hint: "NAME=VALUE, … e.g. brake_mu_scale=1.1 (issue 13's defects)",
    }),
  );
}

/** The twin's truth for a lockstep run: the base and "NAME=VALUE, …" as {NAME: VALUE} (a value
 * that is no number goes as null: the server names the field). */
function twinOf(form) {
  const truth = form.querySelector('[name="twin_truth"]');
  if (truth.disabled) return {};
  const entries = form
    .querySelector('[name="twin_set"]')
    .value.split(/[\s,]+/)
    .filter(Boolean);
  const twinSet = Object.fromEntries(
    entries.map((entry) => {
      const [name, value] = entry.split("=");
      const number = value === undefined || value.trim() === "" ? NaN : Number(value);
      return [name, Number.isFinite(number) ? number : null];
    }),
  );
  return { twin_truth: truth.value, twin_set: twinSet };
}

function planNameField() {
  return h(
    "div",
    { class: "field", dataset: { loc: "plan.name" } },
    h("label", { for: "plan-name" }, "Plan name"),
    h("input", { id: "plan-name", name: "plan_name", value: "custom", maxlength: 64 }),
    h("span", { class: "hint" }, "letters, digits, space . _ -"),
    h("span", { class: "field-error", "aria-live": "polite" }),
  );
}
