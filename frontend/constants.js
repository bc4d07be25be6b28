// Figures the dashboard draws and checks forms against, as the server has them: GET /constants,
// read once after login (analysis/stops.py, worker/plan.py, physics/brakes.py and the recorder
// own them), so no figure is copied here. Labels are the dashboard's own.

import { api } from "./api.js";

const E_LABELS = {
  left_torque: "Left brake torque",
  right_torque: "Right brake torque",
  speed: "Speed",
  chamber_torque: "Chamber torque",
};

/**
 * The server's figures as the views use them, one frozen object handed to each view in its
 * context (app.js), never a module binding that changes after login.
 * @typedef {object} Constants
 * @property {number} acceptanceLimit physics.md §5: a stop passes when E_max < this on every verdict channel (a fraction)
 * @property {Record<string, Record<string, number>>} table3 the paper's Table 3: E_max its bench reached, per road and channel (fractions)
 * @property {[string, string][]} eChannels the error channels of a stop, [key, label]; chamber torque is reported, not in the verdict
 * @property {string[]} verdictChannels the channels a stop's verdict rests on
 * @property {{retarder_only_above_rpm: number, mechanical_only_below_rpm: number}} blending the default blending (paper Section 5.3, Fig. 27)
 * @property {Record<string, [number, number]>} stepRanges plan step ranges: {speed_rpm: [low, high], …}
 * @property {Record<string, Record<string, any>>} stepDefaults a new plan step of each kind, every key of its kind: {brake: {kind, pressure_mpa, …}, …}
 * @property {Record<string, string>} channels recorded channels and their units, without t_s (the time axis)
 */

/**
 * The dashboard's Constants from the body of GET /constants.
 * @returns {Constants}
 */
export function fromServer(c) {
  return Object.freeze({
    acceptanceLimit: c.acceptance_limit,
    table3: c.table3,
    eChannels: c.error_channels.map((key) => [key, E_LABELS[key] || key]),
    verdictChannels: c.verdict_channels,
    blending: c.blending,
    stepRanges: c.step_ranges,
    stepDefaults: c.step_defaults,
    channels: Object.fromEntries(Object.entries(c.channels).filter(([name]) => name !== "t_s")),
  });
}

/** Fetch the server's constants; once after login, before any view is drawn. */
export async function loadConstants() {
  return fromServer(await api("/constants"));
}

/** A turning radius above this (or none) is drawn as straight: R = ∞ has no place on a plot. */
export const STRAIGHT_ABOVE_M = 1e4;

/** The paper's road classes from the slopes (physics/parameters.py road_kind). */
export function roadKind(road) {
  const alpha = road.alpha_deg || 0;
  const beta = road.beta_deg || 0;
  if (alpha === 0 && beta === 0) return "horizontal";
  if (beta === 0) return "longitudinal";
  if (alpha === 0) return "lateral";
  return "combined";
}
