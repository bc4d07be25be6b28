// Figures the dashboard draws and checks forms against, as the server has them: GET /constants
// fills these bindings once after login (analysis/stops.py, worker/plan.py, physics/brakes.py
// and the recorder own them), so no figure is copied here. Labels are the dashboard's own.

import { api } from "./api.js";

const E_LABELS = {
  left_torque: "Left brake torque",
  right_torque: "Right brake torque",
  speed: "Speed",
  chamber_torque: "Chamber torque",
};

/** physics.md §5: a stop passes when E_max < this on every verdict channel (a fraction). */
export let ACCEPTANCE_LIMIT = null;
/** The paper's Table 3: E_max its bench reached, per road and channel (fractions). */
export let TABLE3 = {};
/** The error channels of a stop, [key, label]; chamber torque is reported, not in the verdict. */
export let E_CHANNELS = [];
export let VERDICT_CHANNELS = [];
/** The default blending (paper Section 5.3, Fig. 27): {retarder_only_above_rpm, mechanical_only_below_rpm}. */
export let BLENDING = {};
/** Plan step ranges: {speed_rpm: [low, high], …}. */
export let STEP_RANGES = {};
/** Recorded channels and their units, without t_s (the time axis). */
export let CHANNELS = {};

/** Fetch the server's constants; call once after login, before any view is drawn. */
export async function loadConstants() {
  const c = await api("/constants");
  ACCEPTANCE_LIMIT = c.acceptance_limit;
  TABLE3 = c.table3;
  E_CHANNELS = c.error_channels.map((key) => [key, E_LABELS[key] || key]);
  VERDICT_CHANNELS = c.verdict_channels;
  BLENDING = c.blending;
  STEP_RANGES = c.step_ranges;
  CHANNELS = Object.fromEntries(Object.entries(c.channels).filter(([name]) => name !== "t_s"));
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
