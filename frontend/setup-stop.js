// One custom stop of the setup form: its road (a Table 2 preset, or any φ, α, β) drawn beside it,
// its initial speed, pressure and end speed. Its fields carry the locs of the plan steps they
// become (setup-state.js stopLocs), so the server's 422 message lands beside the field.

import { h, replace } from "./dom.js";
import { numberField, numberIn, selectField } from "./fields.js";
import { roadDiagram } from "./road-diagram.js";
import { stopLocs } from "./setup-state.js";

const STOP_FIELDS = ["phi1", "phi2", "alpha", "beta", "speed", "pressure", "until"];

function presetOptions(roads) {
  return [
    ...Object.keys(roads.presets).map((name) => [name, `${name} (Table 2)`]),
    ["custom", "custom road"],
  ];
}

/** One custom stop's card; its fields carry the locs of its plan steps (`stopLocs`), and write
 * into `stops[index]`; `stepRanges` are the server's plan step ranges (Constants). */
export function stopCard(stops, index, roads, stepRanges, onRemove) {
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
        range: stepRanges.speed_rpm,
      }),
      numberField({
        label: "Brake pressure",
        loc: `${brake}.pressure_mpa`,
        name: "pressure",
        value: stop.pressure,
        unit: "MPa",
        range: stepRanges.pressure_mpa,
        step: 0.1,
      }),
      numberField({
        label: "Brake until",
        loc: `${brake}.until_rpm`,
        name: "until",
        value: stop.until,
        unit: "rpm",
        range: stepRanges.until_rpm,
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
