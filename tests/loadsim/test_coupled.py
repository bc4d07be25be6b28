"""The coupled two-side target, the hard-axle loop body and the axle-bench stop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from trackbench.analysis.offline import axle_summary
from trackbench.loadsim import (
    Axle,
    AxleBench,
    AxleLoop,
    Bench,
    CoupledVehicle,
    Friction,
    IndependentPair,
    RunConfig,
    Sensors,
    make_pair,
    simulate_axle,
)
from trackbench.physics import TABLE2_ROADS, ParameterError, Vehicle
from trackbench.physics.quasistatic import evaluate

H = 0.001
HORIZONTAL = TABLE2_ROADS["horizontal"]
NO_RESISTANCE = Vehicle(rolling_resistance=0.0, drag_coefficient=0.0)
QUIET = Bench(friction=Friction(0.0, 0.0, 0.0), sensors=Sensors.ideal())


def test_equal_unsaturated_brakes_give_the_closed_form_stop():
    """2·J_em·dω/dt = −2·b: ω(t) = ω0 − 2·b·t/(2·J_em), both wheels at one speed."""
    pair = CoupledVehicle(NO_RESISTANCE, HORIZONTAL, 150.0, H)
    j, b = NO_RESISTANCE.spindle_equivalent_inertia, 3000.0
    speeds = []
    for _ in range(3000):
        speeds.append(pair.speed)
        pair.step(-b, -b)
    t = np.arange(3000) * H
    assert_allclose(speeds, 150.0 - 2.0 * b * t / (2.0 * j), rtol=1e-9)
    assert not (pair.saturated_left or pair.saturated_right or pair.pair_locked)
    assert pair.transfer_torque_nm == 0.0 and pair.radius_m == math.inf


def test_resistances_slow_the_pair_as_both_sides_share():
    pair = CoupledVehicle(Vehicle(), HORIZONTAL, 100.0, H)
    rate = pair.step(-1000.0, -1000.0)
    r = pair.left.resistance(100.0) + pair.right.resistance(100.0)
    assert_allclose(rate, (-2000.0 + r) / (2.0 * pair.left.inertia_kgm2))


def test_transfer_torque_is_half_the_brake_difference_until_a_side_saturates():
    pair = CoupledVehicle(NO_RESISTANCE, HORIZONTAL, 100.0, H)
    pair.step(-2000.0, -3000.0)
    assert_allclose(pair.transfer_torque_nm, (3000.0 - 2000.0) / 2.0)
    limit = pair.left.adhesion_torque_nm
    pair.step(-(limit + 600.0), -7000.0)  # side 1 saturates: g_L = T_φ1
    assert pair.saturated_left and not pair.saturated_right and not pair.pair_locked
    assert_allclose(pair.transfer_torque_nm, (7000.0 - limit) / 2.0)
    assert pair.radius_m == math.inf  # the yaw moment stays below M_μ: straight
    before = pair.speed
    rate = pair.step(-(limit + 600.0), -7000.0)
    assert_allclose(rate, -(limit + 7000.0) / (2.0 * pair.left.inertia_kgm2))  # g, not b
    assert pair.speed < before


def test_the_yaw_term_matches_the_physics_library_when_the_vehicle_turns():
    vehicle = Vehicle()
    pair = CoupledVehicle(vehicle, HORIZONTAL, 100.0, H)
    b_l, b_r = 9000.0, 9500.0  # side 1 saturated, side 2 not: 4.1 kN·m apart, it yaws
    speed = pair.wheel.track_speed
    pair.step(-b_l, -b_r)
    lever = vehicle.wheel_radius_m / vehicle.reducer_ratio
    state = evaluate(vehicle, HORIZONTAL, (b_l / lever, b_r / lever), speed * lever)
    assert math.isfinite(pair.radius_m) and pair.radius_m > 0.0
    assert_allclose(pair.radius_m, float(state.radius), rtol=1e-9)
    assert_allclose(pair.transfer_torque_nm * vehicle.reducer_ratio, float(state.transfer_torque))
    assert pair.transfer_torque_nm < (b_r - pair.left.adhesion_torque_nm) / 2.0


def test_the_pair_locks_only_when_both_sides_exceed_their_limits_and_rolls_again():
    pair = CoupledVehicle(NO_RESISTANCE, HORIZONTAL, 100.0, H)
    l1, l2 = pair.left.adhesion_torque_nm, pair.right.adhesion_torque_nm
    pair.step(-(l1 + 3000.0), -(l2 - 1.0))
    assert pair.saturated_left and not pair.pair_locked
    pair.step(-(l1 + 2000.0), -(l2 + 2000.0))
    assert pair.pair_locked and pair.saturated_right
    for _ in range(100):
        pair.step(-(l1 + 2000.0), -(l2 + 2000.0))
    assert pair.speed == 0.0 and pair.wheel.track_speed > 80.0  # the vehicle slides on
    # both at φ·N: 4.2 kN·m apart, the yaw moment beats M_μ, T_d falls below (g_R − g_L)/2
    assert 0.0 < pair.transfer_torque_nm < (l2 - l1) / 2.0 and math.isfinite(pair.radius_m)
    for _ in range(200):  # brakes eased below the limits: the wheels catch up and roll
        pair.step(-0.5 * l1, -0.5 * l2)
    assert not pair.pair_locked and pair.speed == pair.wheel.track_speed > 0.0


def _ideal_axle_run(loop: AxleLoop, brakes: tuple[float, float], n: int) -> np.ndarray:
    j = 97.5
    rig = AxleBench.at_speed(QUIET, Axle(meter_noise_nm=0.0), (j, j), loop.target.speed)
    rows = []
    for _ in range(n):
        t_l, t_r = (
            -b if w > 0.0 else 0.0
            for b, w in zip(brakes, (rig.left.speed, rig.right.speed), strict=True)
        )
        rig.sense(t_l, t_r)
        speed = loop.target.speed
        u = loop.step(t_l, t_r, rig.left.speed, rig.right.speed, rig.shaft.measured_torque_nm)
        rows.append(
            (
                speed,
                0.5 * (rig.left.speed + rig.right.speed),
                loop.transfer_torque_nm,
                rig.shaft.torque_nm,
                *u,
            )
        )
        rig.step(*u, t_l, t_r)
    return np.array(rows)


@pytest.mark.parametrize("variant", ["a", "b", "c", "d"])
def test_axle_loop_is_stable_with_lag_and_delay_and_the_shaft_carries_t_d(variant):
    """Ideal two-spindle bench (2 ms lag, one-period delay, rigid shaft), side 1 saturated."""
    loop = AxleLoop(NO_RESISTANCE, HORIZONTAL, QUIET, variant, 120.0, H, 97.5)
    limit = loop.target.left.adhesion_torque_nm
    rows = _ideal_axle_run(loop, (limit + 800.0, 6500.0), 1500)
    vehicle, bench, wanted, shaft = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
    assert_allclose(wanted[10:], (6500.0 - limit) / 2.0)
    assert np.max(np.abs(bench - vehicle)) < 0.5  # rad/s of 120 (d: 0.01)
    assert np.max(np.abs(shaft[-500:] - wanted[-500:])) < 0.02 * wanted[-1]
    assert np.max(np.abs(rows[:, 4:])) <= QUIET.motor.torque_limit_nm


def test_unsaturated_equal_inertias_leave_the_shaft_with_half_the_brake_difference():
    loop = AxleLoop(NO_RESISTANCE, HORIZONTAL, QUIET, "d", 120.0, H, 97.5)
    rows = _ideal_axle_run(loop, (3000.0, 4000.0), 1000)
    assert_allclose(rows[-300:, 3], 500.0, rtol=0.01)  # (b_R − b_L)/2: Δ = 0
    # Δ ≈ 0: equal commands (0.1 % of the shaft torque, once the observer's disturbance settles)
    assert_allclose(rows[-300:, 4], rows[-300:, 5], atol=0.5)


@pytest.mark.parametrize("pressure", [1.0, 2.0, 3.0])
def test_variant_d_on_the_hard_axle_stop_follows_the_coupled_vehicle(pressure):
    """The headline, loosely (the figures are in `make bench`): E_max < 2 %, inertia ±1 %."""
    s = axle_summary(simulate_axle(RunConfig(layout="axle", pressure_mpa=pressure)))
    assert s["speed_e_max"] < 0.02 and abs(s["inertia_error"]) < 0.01
    assert s["saturated_sides"] == ([] if pressure == 1.0 else ["left"])
    assert s["pair_locked_samples"] == 0
    assert (s["chamber_torque_e_max"] is None) == (pressure == 1.0)


def test_the_shaft_carries_t_d_on_the_3_mpa_hard_axle_stop():
    """Chamber torque E_max against T_d/i_r while rolling: 8.8 % measured (at the onset of
    the lock, where T_d crosses E's 10 % floor at 10 N·m/ms; 3.2 N·m RMS while rolling), bound
    10 %; on the raw speed difference it was 3.6 %, with 12 N·m RMS (issue 14)."""
    run = simulate_axle(RunConfig(layout="axle", pressure_mpa=3.0))
    s = axle_summary(run)
    assert s["chamber_torque_e_max"] < 0.10
    assert s["chamber_torque_rms_error_nm"] < 0.02 * s["peak_transfer_torque_nm"]
    rest = int(np.argmax(run.omega_vehicle_rad_s == 0.0))  # the first standstill
    late = slice(rest - 600, rest - 300)  # side 1 saturated, T_d ≈ 1.07 kN·m held: no offset
    assert run.saturated_left[late].all()
    assert abs(np.mean(run.chamber_torque_nm[late] - run.transfer_torque_nm[late])) < 20.0


def test_independent_pair_has_the_same_interface_and_locks_a_side_on_its_own():
    pair = make_pair("independent", NO_RESISTANCE, HORIZONTAL, QUIET, "d", 100.0, H, 97.5)
    assert isinstance(pair, IndependentPair)
    limit = pair.left.target.params.adhesion_torque_nm
    u = pair.step(-(limit + 100.0), -3000.0, 100.0, 100.0, 0.0)
    assert pair.locked_left and not pair.locked_right and len(u) == 2
    assert pair.target_speed_left == pair.target_speed_right == 100.0  # ω_em[k] before the step
    pair.step(-(limit + 100.0), -3000.0, 100.0, 100.0, 0.0)
    assert pair.target_speed_left < pair.target_speed_right
    assert_allclose(pair.transfer_torque_nm, (3000.0 - limit) / 2.0)


def test_make_pair_and_the_axle_layout_are_validated():
    assert isinstance(make_pair("rigid", Vehicle(), HORIZONTAL, Bench(), "d", 0.0, H), AxleLoop)
    with pytest.raises(ParameterError, match="axle"):
        make_pair("bent", Vehicle(), HORIZONTAL, Bench(), "d", 0.0, H)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="layout"):
        RunConfig(layout="axle", input="ramp")
