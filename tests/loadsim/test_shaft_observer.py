"""The shaft's differential mode estimated (issue 14): the filter against the plant it models,
and the hard-axle loop on its estimates against shafts unlike its model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trackbench.analysis.error import relative_error
from trackbench.loadsim import Axle, AxleBench, AxleLoop, Bench, RunConfig, simulate_axle
from trackbench.loadsim.axle_loop import prepare_axle
from trackbench.loadsim.shaft_observer import ObserverModel, ShaftObserver, steady_gain
from trackbench.physics import TABLE2_ROADS, Vehicle

H = 0.001
J = 97.5  # each side with every flywheel engaged
AXLE = Axle()
SENSORS = Bench().sensors


def model(axle: Axle = AXLE, **changes: float) -> ObserverModel:
    reduced = J / 2
    fields = {
        "reduced_inertia_kgm2": reduced,
        "stiffness_nm_rad": axle.stiffness_nm_rad,
        "damping_nm_s": 2 * axle.damping_ratio * math.sqrt(axle.stiffness_nm_rad * reduced),
        "motor_lag_s": Bench().motor.lag_s,
        "period_s": H,
        "meter_noise_nm": axle.meter_noise_nm,
        "speed_noise_rad_s": SENSORS.speed_noise_rad_s,
        "brake_noise_nm": SENSORS.torque_noise_nm,
        **changes,
    }
    return ObserverModel(**fields)


def test_the_filter_is_stable():
    """The current-estimate error evolves with (I − L·C)·A: every eigenvalue inside the unit
    circle, for the model trusted and for the model allowed an error."""
    for m in (model(), model(model_torque_nm=500.0)):
        A, _, _, C = m.matrices()
        L = m.gain()
        assert max(abs(np.linalg.eigvals((np.eye(m.states) - L @ C) @ A))) < 1.0


def test_it_sees_the_twist_rate_through_the_speed_sensors_noise():
    """Open loop on the noisy two-spindle plant (its own sensors, meter and motors), a
    differential motor torque of 200 N·m at 5 Hz against a brake difference of 100 N·m: the
    estimated twist rate is 10× closer to the truth than the measured speed difference, and
    the shaft torque closer than the meter."""
    rig = AxleBench.at_speed(Bench(), AXLE, (J, J), 100.0, seed=3)
    observer = ShaftObserver(model())
    brakes_left, brakes_right = -1000.0, -1200.0
    rate_errors, measured_errors, torque_errors, meter_errors = [], [], [], []
    for k in range(3000):
        rig.sense(brakes_left, brakes_right)
        left, right, shaft = rig.left, rig.right, rig.shaft
        measured = left.measured_speed - right.measured_speed
        observer.correct(shaft.measured_torque_nm, measured)
        delta = 200.0 * math.sin(2 * math.pi * 5.0 * k * H)
        if k > 500:  # once the filter has settled
            truth = left.speed - right.speed
            rate_errors.append(observer.twist_rate_rad_s - truth)
            measured_errors.append(measured - truth)
            torque_errors.append(observer.shaft_torque_nm - shaft.torque_nm)
            meter_errors.append(shaft.measured_torque_nm - shaft.torque_nm)
        observer.predict(delta, 0.5 * (left.measured_torque - right.measured_torque))
        rig.step(1000.0 + delta, 1200.0 - delta, brakes_left, brakes_right)
    rms = [float(np.sqrt(np.mean(np.square(e)))) for e in (rate_errors, measured_errors)]
    assert rms[0] < 0.1 * rms[1]
    assert np.sqrt(np.mean(np.square(torque_errors))) < 0.5 * np.sqrt(
        np.mean(np.square(meter_errors))
    )


def chamber_rms(pressure: float, axle: Axle = AXLE) -> float:
    """The chamber torque's RMS difference from T_d/i_r while the vehicle rolls (N·m)."""
    run = simulate_axle(RunConfig(layout="axle", pressure_mpa=pressure, axle=axle))
    rolling = int(np.argmax(run.omega_vehicle_rad_s == 0.0))
    error = relative_error(run.chamber_torque_nm[:rolling], run.transfer_torque_nm[:rolling], 1e3)
    return error.difference_rms


def test_the_chamber_torque_follows_t_d_within_the_issues_bounds():
    """Issue 14: ≤ 3 N·m RMS at 1 MPa (T_d ≈ 0), ≤ 5 N·m at 2 MPa (measured 0.7 and 3.2; on the
    raw speed difference it was 11.9 and 11.8)."""
    assert chamber_rms(1.0) <= 3.0
    assert chamber_rms(2.0) <= 5.0


@pytest.mark.parametrize("stiffness", [0.5, 2.0])
@pytest.mark.parametrize("damping_ratio", [0.1, 0.5])
def test_the_loop_stays_stable_with_a_shaft_unlike_its_model(stiffness, damping_ratio):
    """The loop's model is k = 200 kN·m/rad, ζ = 0.3; the bench's shaft here is half or twice
    as stiff and damped at 0.1 or 0.5. Measured: 2.3–10.1 N·m RMS from T_d at 3 MPa (at the
    first loop design, ω_cl 100 rad/s, the stiff and lightly damped shaft diverged)."""
    axle = Axle(stiffness_nm_rad=2e5 * stiffness, damping_ratio=damping_ratio)
    assert chamber_rms(3.0, axle) < 15.0


def test_a_runs_filter_gain_is_solved_before_its_first_stop():
    """The Riccati solve takes milliseconds: `prepare_axle` (the worker calls it before its
    first period) solves the very model every hard-axle stop of the run then uses."""
    steady_gain.cache_clear()
    prepare_axle(Bench(), H)
    assert steady_gain.cache_info().currsize == 1
    AxleLoop(Vehicle(), TABLE2_ROADS["horizontal"], Bench(), "d", 120.0, H)
    assert steady_gain.cache_info().hits == 1 and steady_gain.cache_info().currsize == 1
