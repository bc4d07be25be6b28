// One custom stop of the setup form: its road (a Table 2 preset, or any φ, α, β) drawn beside it,
// its initial speed, pressure and end speed. Its fields carry the locs of the plan steps they
// become (setup-state.js stopLocs), so the server's 422 message lands beside the field.

import { h } from "./dom.js";
import { numberField, numberIn } from "./fields.js";
import { roadFields } from "./road-fields.js";
import { stopLocs } from "./setup-state.js";

const STOP_FIELDS = ["speed", "pressure", "until"];

/** One custom stop's card; its fields carry the locs of its plan steps (`stopLocs`), and write
 * into `stops[index]` (its road: road-fields.js); `stepRanges` are the server's plan step
 * ranges (Constants). */
export function stopCard(stops, index, roads, stepRanges, onRemove) {
  const stop = stops[index];
  const { spin, brake } = stopLocs(stops, index);
  const card = h(
    "fieldset",
    { class: "stop", dataset: { stop: index + 1 } },
    h("legend", null, `Stop ${index + 1}`),
    roadFields(stop, roads, `${brake}.road`),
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
    onRemove
      ? h(
          "button",
          { type: "button", class: "secondary", onclick: onRemove },
          `Remove stop ${index + 1}`,
        )
      : null,
  );
  card.addEventListener("input", (event) => {
    const input = /** @type {HTMLInputElement} */ (event.target);
    if (STOP_FIELDS.includes(input.name)) stop[input.name] = numberIn(input);
  });
  return card;
}
