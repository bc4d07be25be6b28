"""Bench plant: analytic spindle motion, friction signs, motor lag, delay and limits, sensors."""

from __future__ import annotations

import math
import statistics
from dataclasses import replace

import pytest
from numpy.testing import assert_allclose

from trackbench.loadsim import Bench, BenchPlant, Friction, Motor, Sensors
from trackbench.physics import ParameterError

IDEAL = Bench(friction=Friction(0.0, 0.0, 0.0), sensors=Sensors.ideal())


def test_constant_torque_decelerates_linearly_and_stops_at_zero():
    plant = BenchPlant(IDEAL, 50.0, 100.0)
    speeds = [plant.step(0.0, -1000.0) for _ in range(6000)]
    # ω(t) = ω0 − T·t/J, exact for forward Euler with a constant torque; stop at J·ω0/T = 5 s
    assert_allclose(speeds[2999], 100.0 - 1000.0 * 3.0 / 50.0, rtol=1e-12)
    assert abs(speeds.index(0.0) - 4999) <= 1 and speeds[-1] == 0.0  # ±1: float round-off


def test_friction_opposes_rotation_and_grows_with_speed():
    f = Friction(15.0, 0.05, 5e-4)
    assert f.torque(0.0) == 0.0
    assert_allclose(f.torque(100.0), -(15.0 + 5.0 + 5.0))
    assert_allclose(f.torque(-100.0), 25.0)
    assert_allclose(f.scaled(2.0).torque(100.0), -50.0)


def test_motor_reaches_the_plant_one_period_late_then_first_order():
    plant = BenchPlant(IDEAL, 50.0, 100.0)
    torques = []
    for _ in range(10):
        torques.append(plant.motor_torque)
        plant.step(1000.0, 0.0)
    a = math.exp(-IDEAL.period_s / IDEAL.motor.lag_s)
    # k = 0 nothing, k = 1 the command is still in the delay, then 1000·(1 − a^(k−1))
    assert_allclose(torques, [0.0] + [1000.0 * (1.0 - a ** (k - 1)) for k in range(1, 10)])


def test_drive_limits_torque_power_and_speed():
    m = Motor(torque_limit_nm=3000.0, power_limit_w=250e3, speed_limit_rad_s=300.0)
    assert m.limit(5000.0, 10.0) == 3000.0 and m.limit(-5000.0, 10.0) == -3000.0
    assert_allclose(m.limit(5000.0, 125.0), 2000.0)  # 250 kW / 125 rad/s
    assert m.limit(100.0, 300.0) == 0.0 and m.limit(-100.0, 300.0) == -100.0  # braking allowed


def test_sensors_add_seeded_noise_of_the_stated_rms_and_quantise():
    bench = replace(IDEAL, sensors=Sensors(seed=3))
    plant = BenchPlant(bench, 50.0, 100.0)
    speeds, torques = [], []
    for _ in range(4000):
        plant.sense(-1234.5)
        speeds.append(plant.measured_speed)
        torques.append(plant.measured_torque)
    s = bench.sensors
    assert_allclose(statistics.pstdev(speeds), s.speed_noise_rad_s, rtol=0.05)
    assert_allclose(statistics.pstdev(torques), s.torque_noise_nm, rtol=0.05)
    assert_allclose(statistics.fmean(torques), -1234.5, atol=0.5)
    lsb = s.speed_resolution_rad_s
    assert all(abs(w / lsb - round(w / lsb)) < 1e-6 for w in speeds)
    plant.sense(1e6)
    assert plant.measured_torque == s.torque_full_scale_nm  # the meter clips at full scale
    again = BenchPlant(bench, 50.0, 100.0)
    again.sense(-1234.5)
    assert again.measured_speed == speeds[0]  # seeded: runs repeat exactly


def test_bad_parameters_name_the_field():
    with pytest.raises(ParameterError, match="lag_s"):
        Motor(lag_s=0.0)
    with pytest.raises(ParameterError, match="flywheels_kgm2"):
        Bench(flywheels_kgm2=(10.0, -1.0))
    with pytest.raises(ParameterError, match="engaged"):
        Bench().inertia((True,))
