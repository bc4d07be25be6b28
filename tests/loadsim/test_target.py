"""Target G_em: the analytic stop of the emulated inertia, resistances, the locked wheel."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from trackbench.loadsim import VehicleWheel, WheelTarget
from trackbench.physics import TABLE2_ROADS, ParameterError, Vehicle

H = 0.001
NO_RESISTANCE = Vehicle(rolling_resistance=0.0, drag_coefficient=0.0)
HORIZONTAL = TABLE2_ROADS["horizontal"]


def test_reflects_the_physics_vehicle_to_the_spindle():
    v = Vehicle()
    side1, side2 = WheelTarget.of(v, HORIZONTAL, 1), WheelTarget.of(v, HORIZONTAL, 2)
    assert_allclose(side1.inertia_kgm2, v.spindle_equivalent_inertia)
    assert_allclose(side1.inertia_kgm2, (0.5 * 30e3 * 0.31**2 + 25.0) / 3.8**2)
    assert_allclose(side1.wheel_inertia_kgm2, 25.0 / 3.8**2)
    # physics.md §2: φ·N·r/i_r ≈ 5.4 and 9.6 kN·m at the spindle
    assert_allclose(side1.adhesion_torque_nm, 0.45 * 30e3 * 9.81 / 2 * 0.31 / 3.8)
    assert_allclose([side1.adhesion_torque_nm, side2.adhesion_torque_nm], [5.4e3, 9.6e3], rtol=0.01)
    assert_allclose(side1.resistance_nm, 0.05 * 30e3 * 9.81 / 2 * 0.31 / 3.8)
    assert side1.resistance(0.0) == 0.0 and side1.resistance(100.0) < -side1.resistance_nm


def test_constant_brake_torque_gives_the_analytic_stop():
    target = WheelTarget.of(NO_RESISTANCE, HORIZONTAL, 2)
    j, w0, torque = target.inertia_kgm2, 150.0, 4000.0
    wheel = VehicleWheel(target, w0, H)
    speeds = []
    for _ in range(5000):
        speeds.append(wheel.speed)
        wheel.step(-torque)
    speeds_a = np.array(speeds)
    t = np.arange(5000) * H
    moving = speeds_a > 0
    assert_allclose(speeds_a[moving], w0 - torque * t[moving] / j, rtol=1e-9, atol=1e-9)
    assert_allclose(t[moving][-1], j * w0 / torque, atol=H)  # stop time J_eq·ω0/T
    energy = torque * float(np.sum(speeds_a)) * H  # ∫T·ω dt, the brake's work
    assert_allclose(energy, 0.5 * j * w0**2, rtol=2e-3)  # ½·J_eq·ω0²


def test_brake_beyond_adhesion_locks_the_wheel_which_then_spins_down_alone():
    target = WheelTarget.of(NO_RESISTANCE, HORIZONTAL, 1)
    wheel = VehicleWheel(target, 100.0, H)
    over = target.adhesion_torque_nm + 1000.0
    accel = wheel.step(-over)
    assert wheel.locked
    assert_allclose(accel, -1000.0 / target.wheel_inertia_kgm2)  # J_w·ω̇ = T + T_φ
    track_decel = target.adhesion_torque_nm / (target.inertia_kgm2 - target.wheel_inertia_kgm2)
    assert_allclose(wheel.track_speed, 100.0 - track_decel * H)
    for _ in range(200):
        wheel.step(-over)
    assert wheel.speed == 0.0 and wheel.track_speed > 50.0
    for _ in range(400):  # brake released below the limit: the wheel catches up and rolls
        wheel.step(-0.5 * target.adhesion_torque_nm)
    assert not wheel.locked and wheel.speed == wheel.track_speed > 0.0


def test_side_must_be_one_or_two():
    with pytest.raises(ParameterError, match="side"):
        WheelTarget.of(Vehicle(), HORIZONTAL, 3)
