// A road's fields: a Table 2 preset or any φ1 / φ2, α, β, with the vehicle drawn on it (the
// setup's custom stop and the plan editor's brake step). The fields write into a flat road
// {preset, phi1, phi2, alpha, beta}; `roadBody` and `roadView` turn it into a plan step's road
// and back. The fields carry the locs of the step's road, so the server's 422 lands beside them.

import { h, replace } from "./dom.js";
import { numberField, numberIn, selectField } from "./fields.js";
import { roadDiagram } from "./road-diagram.js";

const ROAD_FIELDS = ["phi1", "phi2", "alpha", "beta"];

const flat = (body) => ({
  phi1: body.phi[0],
  phi2: body.phi[1],
  alpha: body.alpha_deg,
  beta: body.beta_deg,
});

/** A plan step's road from the flat road. */
export function roadBody(road) {
  return { phi: [road.phi1, road.phi2], alpha_deg: road.alpha, beta_deg: road.beta };
}

/** The flat road of a plan step's road: named by the Table 2 preset it equals, or "custom". */
export function roadView(body, presets) {
  const road = flat(body);
  const same = JSON.stringify(road);
  const preset = Object.keys(presets).find((name) => JSON.stringify(flat(presets[name])) === same);
  return { preset: preset ?? "custom", ...road };
}

function presetOptions(roads) {
  return [
    ...Object.keys(roads.presets).map((name) => [name, `${name} (Table 2)`]),
    ["custom", "custom road"],
  ];
}

/**
 * The road's fields and its drawing; they write into `road` as they change. `loc`: where the
 * server's 422 names this road ("plan.steps[1].road"); `disabled`: read only.
 */
export function roadFields(road, roads, loc, disabled = false) {
  const [phiLow, phiHigh] = roads.ranges.phi;
  const diagram = h("div", { class: "diagram" });
  const fields = h(
    "div",
    { class: "road-fields" },
    h(
      "div",
      { class: "row" },
      selectField({
        label: "Road",
        loc,
        name: "preset",
        options: presetOptions(roads),
        value: road.preset,
        disabled,
      }),
    ),
    h(
      "div",
      { class: "row", dataset: { loc: `${loc}.phi` } },
      numberField({
        label: "φ1 (left, low)",
        name: "phi1",
        value: road.phi1,
        range: [phiLow, phiHigh],
        step: 0.01,
        disabled,
      }),
      numberField({
        label: "φ2 (right, high)",
        name: "phi2",
        value: road.phi2,
        range: [phiLow, phiHigh],
        step: 0.01,
        disabled,
      }),
      h("span", { class: "field-error pair-error", "aria-live": "polite" }),
    ),
    h(
      "div",
      { class: "row" },
      numberField({
        label: "α longitudinal slope",
        loc: `${loc}.alpha_deg`,
        name: "alpha",
        value: road.alpha,
        unit: "°, > 0 uphill",
        range: roads.ranges.alpha_deg,
        disabled,
      }),
      numberField({
        label: "β lateral slope",
        loc: `${loc}.beta_deg`,
        name: "beta",
        value: road.beta,
        unit: "°, > 0 left side lower",
        range: roads.ranges.beta_deg,
        disabled,
      }),
    ),
    diagram,
  );
  /** @type {(name: string) => HTMLInputElement} */
  const field = (name) => fields.querySelector(`[name="${name}"]`);
  const draw = () => replace(diagram, roadDiagram(roadBody(road)));
  fields.addEventListener("input", (event) => {
    const input = /** @type {HTMLInputElement} */ (event.target);
    if (input.name === "preset") {
      road.preset = input.value;
      const preset = roads.presets[input.value];
      if (preset) {
        Object.assign(road, flat(preset));
        for (const name of ROAD_FIELDS) field(name).value = road[name];
      }
    } else if (ROAD_FIELDS.includes(input.name)) {
      road[input.name] = numberIn(input);
      road.preset = "custom";
      field("preset").value = "custom";
    }
    draw();
  });
  draw();
  return fields;
}
