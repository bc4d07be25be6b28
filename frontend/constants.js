// Figures the dashboard draws that the API does not (yet) serve, each with its source.

/** physics.md §5: a stop passes when E_max < 5 % on every verdict channel. */
export const ACCEPTANCE_LIMIT = 0.05;

/** The paper's Table 3 (E_max its bench reached), copied from backend analysis/stops.py TABLE3. */
export const TABLE3 = {
  horizontal: { left_torque: 0.017, right_torque: 0.016, speed: 0.009 },
  longitudinal: { left_torque: 0.023, right_torque: 0.032, speed: 0.029 },
  lateral: { left_torque: 0.035, right_torque: 0.027, speed: 0.035 },
};

/** The error channels of a stop (analysis/stops.py CHANNELS); chamber torque is not in the verdict. */
export const E_CHANNELS = [
  ["left_torque", "Left brake torque"],
  ["right_torque", "Right brake torque"],
  ["speed", "Speed"],
  ["chamber_torque", "Chamber torque"],
];
export const VERDICT_CHANNELS = ["left_torque", "right_torque", "speed"];

/** Blending (paper Section 5.3, Fig. 27; physics BrakeSystem defaults): not settable by the API. */
export const BLENDING = { retarderOnlyAboveRpm: 1000, mechanicalOnlyBelowRpm: 500 };

/** Plan step ranges (backend worker/plan.py _RANGES). */
export const STEP_RANGES = {
  speed_rpm: [1, 3000],
  pressure_mpa: [0, 10],
  until_rpm: [0, 3000],
};

/** Recorded channels and their units (backend worker/recorder.py CHANNELS, without t_s). */
export const CHANNELS = {
  step: "",
  speed_rpm_left: "rpm",
  speed_rpm_right: "rpm",
  target_rpm_left: "rpm",
  target_rpm_right: "rpm",
  brake_torque_nm_left: "N·m",
  brake_torque_nm_right: "N·m",
  chamber_torque_nm: "N·m",
  transfer_torque_nm: "N·m",
  radius_m: "m",
  motor_cmd_nm_left: "N·m",
  motor_cmd_nm_right: "N·m",
  motor_torque_nm_left: "N·m",
  motor_torque_nm_right: "N·m",
  pressure_cmd_mpa_left: "MPa",
  pressure_cmd_mpa_right: "MPa",
  line_pressure_mpa_left: "MPa",
  line_pressure_mpa_right: "MPa",
  retarder_cmd_pct_left: "%",
  retarder_cmd_pct_right: "%",
  retarder_torque_nm_left: "N·m",
  retarder_torque_nm_right: "N·m",
  disc_temp_c_left: "°C",
  disc_temp_c_right: "°C",
  loop_us: "µs",
};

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
