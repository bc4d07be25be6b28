// What each stop's figures rest on, and the second question, as report.py draws them: the lag
// applied and E without it, the fitted lag (reported, never applied), what the masks and the
// spike filter took; the load simulation against its own vehicle and the brakes against their
// model; the sentence saying what E measures where it is not the load simulation.

import { h, table } from "./dom.js";
import { num, pct, text } from "./format.js";

const SIDES = ["left", "right"];

function ms(seconds) {
  return seconds === null || seconds === undefined ? "—" : `${num(seconds * 1e3, 1)} ms`;
}

function perChannel(mapping, channels, show = text) {
  return channels.map((c) => show((mapping || {})[c])).join(" / ");
}

/** Per stop: the lag applied (the link's, measured), E without it, the fitted torque lag
 * (flagged at its bound), masked samples and removed spikes. */
export function basisTable(results, verdictChannels) {
  if (!results || results.length === 0) return h("p", { class: "muted" }, "No stop was compared.");
  return table(
    "basis",
    [
      "Stop",
      "Reference",
      "Lag applied (the link's, measured)",
      "E_max without it: left / right / speed",
      "Torque lag fitted, not applied: left / right",
      "Masked samples",
      "Spikes removed",
    ],
    results.map((r, k) => [
      String(k + 1),
      text(r.reference || "nominal models"),
      ms((r.lag_s || {}).left_torque),
      perChannel(r.e_max_unaligned, verdictChannels, pct),
      ["left_torque", "right_torque"]
        .map(
          (c) =>
            ms((r.fitted_lag_s || {})[c]) + ((r.fit_at_bound || {})[c] ? " (at its bound)" : ""),
        )
        .join(" / "),
      perChannel(r.masked, verdictChannels),
      perChannel(r.removed, verdictChannels),
    ]),
  );
}

/** Per stop: the bench against the emulated vehicle, the inertias, the motor's limit, the
 * chamber torque against the vehicle's own T_d, the brakes against the reference's model. */
export function fidelityTable(results) {
  if (!results || results.length === 0) return h("p", { class: "muted" }, "No stop was compared.");
  return table(
    "fidelity",
    [
      "Stop",
      "Speed E_max against the emulated vehicle",
      "Inertia the brakes felt − the vehicle's",
      "Rig inertia fitted − nominal",
      "Loading motor at its limit",
      "Chamber torque against the vehicle's T_d: E_max, RMS",
      "Brakes − their model: left / right",
    ],
    results.map((r, k) => {
      const f = r.fidelity || {};
      return [
        String(k + 1),
        pct(f.speed_e_max),
        pct(f.inertia_error),
        pct(f.rig_inertia_error),
        f.motor_at_limit_s === undefined || f.motor_at_limit_s === null
          ? "—"
          : `${num(f.motor_at_limit_s, 3)} s`,
        f.chamber_rms_nm === undefined || f.chamber_rms_nm === null
          ? "—"
          : `${pct(f.chamber_e_max)}, ${num(f.chamber_rms_nm, 1)} N·m`,
        SIDES.map((side) => pct((r.brake_model || {})[side])).join(" / "),
      ];
    }),
  );
}

/** The stops whose E measures something else than the load simulation, and what. */
export function attributions(results) {
  const items = (results || [])
    .map((r, k) => [k + 1, r.attribution])
    .filter(([, sentence]) => sentence);
  return items.length
    ? h(
        "ul",
        { class: "attribution" },
        items.map(([k, sentence]) => h("li", null, `Stop ${k}: ${sentence}`)),
      )
    : null;
}

/** The twin's truth a run recorded (settings.twin) through `pairs`, or why there is none. */
export function truthOf(settings, pairs) {
  if (!("twin" in settings))
    return h("p", null, "Not recorded: the run is older than the twin's truth (a nominal twin).");
  if (settings.twin === null)
    return h(
      "p",
      null,
      "None set by the run: the bench's own hardware (or the twin on its own clock).",
    );
  return pairs(settings.twin);
}
