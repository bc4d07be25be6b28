"""Summaries of offline load-simulation runs (loadsim/runner.py): speed E, the inertia the
bench presented, and on the hard axle the chamber torque's E, with the counts behind them."""

from __future__ import annotations

from typing import Any

import numpy as np

from trackbench.analysis.error import FLOOR_FRACTION, relative_error
from trackbench.analysis.inertia import equivalent_inertia
from trackbench.loadsim.runner import AxleRun, LoadSimRun


def inertia_window(run: LoadSimRun) -> slice:
    """Samples for the inertia fit: from the start until the vehicle first falls below the E
    floor or its wheel locks (the emulated inertia is J_em only while rolling)."""
    w = run.omega_vehicle_rad_s
    out = (np.abs(w) < FLOOR_FRACTION * np.max(np.abs(w))) | run.locked
    stop = int(np.argmax(out)) if out.any() else w.size
    return slice(0, stop)


def summary(run: LoadSimRun) -> dict[str, Any]:
    """speed_e_max, speed_rms_error_rad_s, inertia_error and the counts behind them."""
    fs = 1.0 / run.config.bench.period_s
    speed = relative_error(run.omega_bench_rad_s, run.omega_vehicle_rad_s, fs)
    window = inertia_window(run)
    w = run.omega_bench_rad_s[window]
    net = run.brake_torque_nm[window] + np.array([run.target.resistance(x) for x in w])
    j_sim = equivalent_inertia(run.t_s[window], w, net)
    cfg = run.config
    return {
        "speed_e_max": speed.e_max,
        "speed_rms_error_rad_s": speed.rms_error,
        "inertia_error": j_sim / run.target.inertia_kgm2 - 1.0,
        "masked_samples": speed.masked,
        "removed_samples": speed.removed,
        "samples": speed.samples,
        "input": cfg.input,
        "variant": cfg.variant,
        "pressure_mpa": cfg.pressure_mpa if cfg.input == "stop" else None,
        "side": cfg.side,
        "vehicle_inertia_kgm2": run.target.inertia_kgm2,
        "simulated_inertia_kgm2": j_sim,
        "bench_inertia_kgm2": run.choice.inertia_kgm2,
        "flywheel_inertia_kgm2": run.choice.inertia_kgm2 - cfg.bench.base_inertia_kgm2,
        "flywheels": run.choice.reason,
        "locked_samples": int(np.count_nonzero(run.locked)),
        "peak_motor_torque_nm": float(np.max(np.abs(run.motor_torque_nm))),
        "duration_s": float(run.t_s[-1]) if run.t_s.size else 0.0,
    }


def axle_summary(run: AxleRun) -> dict[str, Any]:
    """As `summary`, plus the chamber-torque error and which side saturated.

    The inertia the bench presents: `_presented_inertia`. The chamber error is E of the shaft
    torque against T_d/i_r while the vehicle rolls, up to its standstill (physics.md §5: E is
    undefined at standstill; a shaft at rest keeps the twist it stopped with while the model's
    brakes, with nothing to oppose, give T_d = 0 or chatter with the spindles); it is None when
    no side saturated (T_d is then the torque meters' noise and E has no meaning).
    """
    fs = 1.0 / run.config.bench.period_s
    speed = relative_error(run.omega_bench_rad_s, run.omega_vehicle_rad_s, fs)
    w_v = run.omega_vehicle_rad_s
    left = run.target.left
    j_sim = _presented_inertia(run)
    saturated = [
        name
        for name, flags in (("left", run.saturated_left), ("right", run.saturated_right))
        if flags.any()
    ]
    at_rest = w_v == 0.0
    rolling = slice(0, int(np.argmax(at_rest)) if at_rest.any() else w_v.size)
    chamber = (
        relative_error(run.chamber_torque_nm[rolling], run.transfer_torque_nm[rolling], fs)
        if saturated
        else None
    )
    cfg = run.config
    return {
        "speed_e_max": speed.e_max,
        "speed_rms_error_rad_s": speed.rms_error,
        "inertia_error": j_sim / left.inertia_kgm2 - 1.0,
        "masked_samples": speed.masked,
        "removed_samples": speed.removed,
        "samples": speed.samples,
        "chamber_torque_e_max": chamber.e_max if chamber else None,
        "chamber_torque_rms_error_nm": chamber.rms_error if chamber else None,
        "chamber_masked_samples": chamber.masked if chamber else None,
        "saturated_sides": saturated,
        "saturated_samples": {
            "left": int(np.count_nonzero(run.saturated_left)),
            "right": int(np.count_nonzero(run.saturated_right)),
        },
        "pair_locked_samples": int(np.count_nonzero(run.pair_locked)),
        "peak_transfer_torque_nm": float(np.max(np.abs(run.transfer_torque_nm))),
        "input": cfg.input,
        "variant": cfg.variant,
        "pressure_mpa": cfg.pressure_mpa,
        "bench": "axle",
        "vehicle_inertia_kgm2": left.inertia_kgm2,
        "simulated_inertia_kgm2": j_sim,
        "bench_inertia_kgm2": run.choice.inertia_kgm2,
        "flywheel_inertia_kgm2": run.choice.inertia_kgm2 - cfg.bench.base_inertia_kgm2,
        "flywheels": run.choice.reason,
        "peak_motor_torque_nm": {
            "left": float(np.max(np.abs(run.motor_left_nm))),
            "right": float(np.max(np.abs(run.motor_right_nm))),
        },
        "duration_s": float(run.t_s[-1]) if run.t_s.size else 0.0,
    }


def _presented_inertia(run: AxleRun) -> float:
    """The inertia each side presented, fitted against what drives the model,
    J·(ω_k − ω_0) = ∫(−(g_L + g_R) + R_L + R_R)/2 dt with g_i = min(b_i, T_φi) of the measured
    torques, up to the E floor or a pair lock."""
    w_v = run.omega_vehicle_rad_s
    out = (np.abs(w_v) < FLOOR_FRACTION * np.max(np.abs(w_v))) | run.pair_locked
    window = slice(0, int(np.argmax(out)) if out.any() else w_v.size)
    left, right = run.target.left, run.target.right
    w = run.omega_bench_rad_s[window]
    ground = np.minimum(-run.torque_left_nm[window], left.adhesion_torque_nm) + np.minimum(
        -run.torque_right_nm[window], right.adhesion_torque_nm
    )
    resistance = np.array([left.resistance(x) + right.resistance(x) for x in w])
    return equivalent_inertia(run.t_s[window], w, 0.5 * (resistance - ground))
