// The Table 3 style table: E_max per channel per stop against the stop's limit, pass or fail per
// cell, the paper's figure for that road beside it (as report.py draws it).

import { h } from "./dom.js";
import { num, pct, text } from "./format.js";

/** @param {import("./constants.js").Constants} constants */
function cell(result, channel, constants) {
  const verdict = constants.verdictChannels.includes(channel);
  const e = (result.e_max || {})[channel];
  const limit = result.limit || constants.acceptanceLimit;
  const within = e !== null && e !== undefined && e < limit;
  const paper = (result.table3 || constants.table3[result.road] || {})[channel];
  const note = (result.notes || {})[channel];
  const rms = (result.difference_rms || {})[channel];
  const peak = (result.difference_peak || {})[channel];
  // the chamber torque against T_d in N·m too (error.py step 6): T_d passes through zero
  const difference =
    channel === "chamber_torque" &&
    rms !== null &&
    rms !== undefined &&
    peak !== null &&
    peak !== undefined
      ? h("span", { class: "difference" }, `RMS ${num(rms, 1)} N·m, peak ${num(peak, 0)} N·m`)
      : null;
  let mark = null;
  if (verdict) mark = h("span", { class: within ? "pass" : "fail" }, within ? "pass" : "fail");
  else if (e !== null && e !== undefined)
    mark = h("span", { class: "reported" }, within ? "within limit" : "over limit");
  return h(
    "td",
    {
      class: verdict ? (within ? "cell-pass" : "cell-fail") : "",
      dataset: { channel },
    },
    pct(e),
    " ",
    mark,
    paper !== undefined ? h("span", { class: "paper" }, `paper ${pct(paper, 1)}`) : null,
    difference,
    note ? h("span", { class: "note" }, note) : null,
  );
}

/**
 * The table of a run's results (the run's `results`, or the report's).
 * @param {import("./constants.js").Constants} constants
 */
export function table3(
  results,
  constants,
  caption = "E_max per channel and stop against the stop's limit; beside it the paper's Table 3 figure for that road",
) {
  if (!results || results.length === 0) return h("p", { class: "muted" }, "No stop was compared.");
  return h(
    "table",
    { class: "table3" },
    h("caption", null, caption),
    h(
      "thead",
      null,
      h(
        "tr",
        null,
        h("th", null, "Stop"),
        h("th", null, "Road"),
        h("th", null, "p / MPa"),
        h("th", null, "Limit"),
        constants.eChannels.map(([key, label]) =>
          h(
            "th",
            null,
            constants.verdictChannels.includes(key)
              ? label
              : `${label} (reported, not in the verdict)`,
          ),
        ),
        h("th", null, "Verdict"),
      ),
    ),
    h(
      "tbody",
      null,
      results.map((r, k) =>
        h(
          "tr",
          null,
          h("td", null, String(k + 1)),
          h("td", null, text(r.road)),
          h("td", null, text(r.pressure_mpa)),
          h("td", null, pct(r.limit || constants.acceptanceLimit, 1)),
          constants.eChannels.map(([key]) => cell(r, key, constants)),
          h(
            "td",
            null,
            h("span", { class: r.verdict === "pass" ? "pass" : "fail" }, text(r.verdict)),
          ),
        ),
      ),
    ),
  );
}
