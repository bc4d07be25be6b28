"""Time-domain stop: energy balance, analytic stop, lock transitions, yaw, the pressure profile."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from trackbench.physics import (
    TABLE2_ROADS,
    BrakeSystem,
    ModelRangeError,
    ParameterError,
    PressureProfile,
    Road,
    Vehicle,
    simulate_stop,
    speed_from_spindle_rpm,
)
from trackbench.physics.quasistatic import road_loads, steering_resistance

V, BRAKES = Vehicle(), BrakeSystem()
V0 = speed_from_spindle_rpm(V, 1500.0)


def dissipated_work(run) -> float:
    """∫(F1·v1 + F2·v2 + M·|ψ̇| + Σ(T_b − F_b·r)·ω) dt from the recorded series (trapezoid),
    independent of the step: the body's losses, and the wheels' (their brake against the
    ground's force on them; zero while a wheel rolls, the slip's loss while it is locked)."""
    F, v = run.resultant_force_n, run.track_speed_mps
    body = (
        F[:, 0] * v[:, 0] + F[:, 1] * v[:, 1] + run.steering_moment_nm * np.abs(run.yaw_rate_rad_s)
    )
    on_wheels = run.brake_torque_nm - run.ground_brake_force_n * run.vehicle.wheel_radius_m
    wheels = (on_wheels * run.wheel_speed_rad_s).sum(axis=1)
    return float(np.trapezoid(body + wheels, run.t_s))


@pytest.mark.parametrize("road", sorted(TABLE2_ROADS))
@pytest.mark.parametrize("pressure_mpa", [1.0, 2.0, 3.0])
def test_kinetic_energy_lost_equals_the_work_of_the_forces(road, pressure_mpa):
    run = simulate_stop(V, TABLE2_ROADS[road], BRAKES, PressureProfile.constant(pressure_mpa), V0)
    assert run.stopped
    ke = run.kinetic_energy_j()
    assert_allclose(ke[0] - ke[-1], dissipated_work(run), rtol=5e-3)  # issue 2: within 0.5 %


def test_energy_balance_holds_while_the_vehicle_yaws():
    v = V.replace(lateral_resistance=(0.05, 0.08))
    run = simulate_stop(v, TABLE2_ROADS["horizontal"], BRAKES, PressureProfile.constant(3.0), V0)
    assert run.heading_rad[-1] > 0.01  # it turned towards side 2
    ke = run.kinetic_energy_j()
    assert_allclose(ke[0] - ke[-1], dissipated_work(run), rtol=5e-3)


def test_constant_torque_stop_matches_the_closed_form():
    """No resistances, no retarder, a fast lag: a = 2·T/(r·(m + 2·J_w/r²)), t_stop = v0/a (+ the
    lag τ and the valve's dead time): the rolling wheels' inertia is braked too, as in the
    target's J_eq."""
    v = V.replace(rolling_resistance=0.0, drag_coefficient=0.0)
    b = BrakeSystem(
        retarder_only_above_rpm=1e9, mechanical_only_below_rpm=1e9, pressure_time_constant_s=1e-3
    )
    road = Road(phi=(1.5, 1.5))
    run = simulate_stop(v, road, b, PressureProfile.constant(1.0), V0, dt_s=1e-3)
    torque = b.mechanical_ratio * b.mechanical_gain_nm_per_pa * 1e6
    r = v.wheel_radius_m
    decel = 2 * torque / (r * (v.mass_kg + 2 * v.wheel_inertia_kgm2 / r**2))
    assert_allclose(run.t_s[-1], V0 / decel + 1e-3 + b.pressure_dead_time_s, rtol=2e-4)
    assert not run.locked.any() and run.heading_rad[-1] == 0.0


def test_side_1_locks_at_2_mpa_but_not_at_1_mpa_on_the_horizontal_road():
    low = simulate_stop(V, TABLE2_ROADS["horizontal"], BRAKES, PressureProfile.constant(1.0), V0)
    high = simulate_stop(V, TABLE2_ROADS["horizontal"], BRAKES, PressureProfile.constant(2.0), V0)
    assert not low.locked.any()
    assert high.locked[:, 0].any() and not high.locked[:, 1].any()
    # locked: the ground force is the adhesion limit and the wheel slips behind its track
    locked = high.locked[:-1, 0]
    assert_allclose(high.ground_brake_force_n[:-1, 0][locked], 0.45 * V.weight_n / 2)
    # ≤ up to rounding: at the lock instant the wheel still turns with its track
    slip = high.wheel_speed_rad_s[:-1, 0] * V.wheel_radius_m <= high.track_speed_mps[:-1, 0] * (
        1 + 1e-12
    )
    assert slip[locked].all()
    fb = high.ground_brake_force_n[:-1]
    pulled = locked & (fb[:, 1] > fb[:, 0])  # the locked side brakes less than the rolling one
    assert pulled.sum() > 100
    assert_allclose(
        high.transfer_torque_nm[:-1][pulled], V.wheel_radius_m * (fb[pulled, 1] - fb[pulled, 0]) / 2
    )  # R = ∞: no yaw here


def test_a_hard_lock_spins_the_wheel_down_to_standstill():
    run = simulate_stop(V, TABLE2_ROADS["horizontal"], BRAKES, PressureProfile.constant(3.0), V0)
    k = int(np.argmax(run.locked[:, 0]))
    # the pressure is still rising through its lag: (T_b − φ·N·r)/J_w grows from 0 to ≈ 500
    # rad/s², so the wheel stops within about 0.2 s, while the vehicle has hardly slowed
    stop = k + int(np.argmax(run.wheel_speed_rad_s[k:, 0] == 0.0))
    assert run.t_s[stop] - run.t_s[k] < 0.25
    assert run.speed_mps[stop] > 0.85 * run.speed_mps[k]
    assert np.all(run.wheel_speed_rad_s[stop:, 0] == 0.0)  # held: T_b stays above φ·N·r


def test_result_does_not_depend_on_the_step():
    runs = [
        simulate_stop(
            V, TABLE2_ROADS["lateral"], BRAKES, PressureProfile.constant(3.0), V0, dt_s=dt
        )
        for dt in (0.005, 0.001)
    ]
    assert_allclose(runs[0].t_s[-1], runs[1].t_s[-1], rtol=5e-3)
    assert_allclose(runs[0].heading_rad[-1], runs[1].heading_rad[-1], rtol=0.05)


def test_blending_leaves_the_retarder_alone_above_1000_rpm():
    run = simulate_stop(V, TABLE2_ROADS["horizontal"], BRAKES, PressureProfile.constant(1.0), V0)
    spindle_rpm = run.spindle_speed_rad_s[:, 0] * 60 / (2 * math.pi)
    above = spindle_rpm > 1000
    assert np.all(run.line_pressure_pa[above, 0] == 0.0)
    assert np.all(run.line_pressure_pa[spindle_rpm < 900, 0] > 0.0)


def test_pressure_profile_interpolates_and_holds():
    p = PressureProfile((0.5, 1.5), (0.0, 2.0))
    assert [p.at(t) for t in (0.0, 0.5, 1.0, 1.5, 9.0)] == [0.0, 0.0, 1.0, 2.0, 2.0]
    with pytest.raises(ParameterError, match="times_s"):
        PressureProfile((1.0, 1.0), (0.0, 1.0))
    with pytest.raises(ParameterError, match="pressures_mpa"):
        PressureProfile((0.0,), (-1.0,))


def test_a_ramp_profile_delays_the_lock():
    step = simulate_stop(V, TABLE2_ROADS["horizontal"], BRAKES, PressureProfile.constant(3.0), V0)
    # the mechanical brake joins below 1000 rpm, about 4 s in: the ramp is still rising then
    ramp = simulate_stop(
        V, TABLE2_ROADS["horizontal"], BRAKES, PressureProfile((0.0, 8.0), (0.0, 3.0)), V0
    )
    first_lock = [run.t_s[np.argmax(run.locked[:, 0])] for run in (step, ramp)]
    assert first_lock[1] > first_lock[0]


def test_outside_the_model_range_no_run_is_made():
    with pytest.raises(ModelRangeError, match="lateral_sliding"):
        simulate_stop(V, Road(beta_deg=30), BRAKES, PressureProfile.constant(1.0), V0)
    with pytest.raises(ParameterError, match="initial_speed_mps"):
        simulate_stop(V, Road(), BRAKES, PressureProfile.constant(1.0), 0.0)


def test_no_brake_runs_out_of_time_without_stopping():
    run = simulate_stop(V, Road(), BRAKES, PressureProfile.constant(0.0), 1.0, max_time_s=1.0)
    assert not run.stopped and run.speed_mps[-1] > 0


def test_on_a_combined_slope_the_vehicle_yaws_the_way_the_net_moment_turns_it():
    """α = β = 10°: the net steering resistance towards side 1 is negative (−566 N·m, gravity's
    pull about the turning centre), so with even brakes the vehicle yaws towards side 1 (ψ̇ < 0)
    and never the other way (before the fix: ψ̇ > 0 in 359 of 718 steps at 1 MPa)."""
    road = Road(phi=(0.7, 0.7), alpha_deg=10.0, beta_deg=10.0)
    loads = road_loads(V, road.alpha, road.beta)
    assert float(steering_resistance(V, loads, -1.0)[2]) < 0.0
    run = simulate_stop(V, road, BRAKES, PressureProfile.constant(1.0), V0)
    assert (run.yaw_rate_rad_s <= 0.0).all() and run.heading_rad[-1] < 0.0
    ke = run.kinetic_energy_j()
    # the slope's pull is among the resultant forces, gravity's yaw moment in M_s·|ψ̇| (< 0)
    assert_allclose(ke[0] - ke[-1], dissipated_work(run), rtol=5e-3)


def test_the_stops_brakes_are_the_twins_retarder_lag_valve_dead_time_and_fade():
    """physics.brakes as the twin and the reference have them: the retarder's field rises with
    its 40 ms lag (63 % after one τ), and pads that fade from 30 °C lengthen the stop."""
    run = simulate_stop(V, TABLE2_ROADS["horizontal"], BRAKES, PressureProfile.constant(1.0), V0)
    tau = round(BRAKES.retarder_time_constant_s / 0.005)  # steps of 5 ms
    torque = run.brake_torque_nm[:, 0]  # the field of step k: 1 − e^(−(k + 1)·Ts/τ)
    assert torque[0] == pytest.approx((1 - math.exp(-1 / tau)) * torque[10 * tau], rel=0.02)
    assert torque[tau - 1] == pytest.approx((1 - math.exp(-1)) * torque[10 * tau], rel=0.02)
    faded = BrakeSystem(fade_onset_c=30.0, fade_per_100k=1.0)
    hot = simulate_stop(V, TABLE2_ROADS["horizontal"], faded, PressureProfile.constant(3.0), V0)
    cold = simulate_stop(V, TABLE2_ROADS["horizontal"], BRAKES, PressureProfile.constant(3.0), V0)
    assert hot.t_s[-1] > cold.t_s[-1] * 1.01
