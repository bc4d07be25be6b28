"""The twin's physics: spindles, brakes, disc, hard axle — against closed forms."""

from __future__ import annotations

import dataclasses

import pytest
from numpy.testing import assert_allclose

from trackbench.bench.twin_model import Axle, Disc, TwinModel, TwinParameters
from trackbench.loadsim.plant import Bench, Friction, Sensors
from trackbench.physics.brakes import BrakeSystem

QUIET = Bench(friction=Friction(0.0, 0.0, 0.0), sensors=Sensors.ideal())
J = 10.0 + 12.5 + 25.0 + 50.0  # J0 and all three flywheels (engaged by default)


def model(axle: str = "independent", meter_noise_nm: float = 5.0, **changes: object) -> TwinModel:
    shaft = Axle(mode=axle, meter_noise_nm=meter_noise_nm)  # type: ignore[arg-type]
    return TwinModel(TwinParameters(bench=QUIET, axle=shaft, **changes))  # type: ignore[arg-type]


def run(m: TwinModel, seconds: float) -> None:
    for _ in range(round(seconds / m.period_s)):
        m.step()


def test_motor_torque_accelerates_the_spindle_inertia():
    m = model()
    m.commands.motor_enable, m.commands.motor_torque_nm = True, [1000.0, 500.0]
    run(m, 2.0)
    # ω = T·(t − lag − delay)/J, the 2 ms lag and 1 ms delay shift the ramp by 3 ms
    assert_allclose(m.speeds_rad_s, [1000 * (2.0 - 0.003) / J, 500 * (2.0 - 0.003) / J], rtol=2e-3)


def test_safe_torque_off_removes_the_motor():
    m = model()
    m.commands.motor_enable, m.commands.motor_torque_nm = True, [1000.0, 1000.0]
    for _ in range(500):
        m.step(safe_torque_off=True)
    assert m.speeds_rad_s == (0.0, 0.0)


def test_mechanical_brake_stops_the_spindle_at_the_closed_form_time():
    brakes = BrakeSystem(pressure_time_constant_s=1e-3)
    m = model(brakes=brakes)
    m.commands.motor_enable, m.commands.motor_torque_nm = True, [3000.0, 3000.0]
    run(m, 3.0)
    w0 = m.speeds_rad_s[0]
    m.commands.motor_enable, m.commands.pressure_pa = False, [1e6, 1e6]
    t = 0.0
    while m.speeds_rad_s[0] > 0:
        m.step()
        t += m.period_s
    torque = brakes.mechanical_gain_nm_per_pa * 1e6
    assert_allclose(t, J * w0 / torque, rtol=0.01)


def test_disc_temperature_rise_is_the_braking_energy_over_its_heat_capacity():
    disc = Disc(cooling_w_k=0.0)
    m = model(brakes=BrakeSystem(pressure_time_constant_s=1e-3, disc=disc))
    m.commands.motor_enable, m.commands.motor_torque_nm = True, [3000.0, 3000.0]
    run(m, 2.0)
    energy = 0.5 * J * m.speeds_rad_s[0] ** 2
    m.commands.motor_enable, m.commands.pressure_pa = False, [2e6, 2e6]
    run(m, 2.0)
    assert m.speeds_rad_s[0] == 0.0
    assert_allclose(m.sides[0].disc_c - disc.ambient_c, energy / disc.heat_capacity_j_k, rtol=0.01)


def test_the_hard_axle_keeps_both_sides_together_and_its_meter_reads_the_split():
    """Rigid axle, equal inertias: the shaft carries half the torque difference."""
    m = model("rigid", meter_noise_nm=0.0)
    m.commands.motor_enable, m.commands.motor_torque_nm = True, [1500.0, 500.0]
    run(m, 1.0)
    left, right = m.speeds_rad_s
    assert_allclose(left, right, rtol=1e-3)
    assert_allclose(left, 2000 * (1.0 - 0.003) / (2 * J), rtol=5e-3)
    assert_allclose(m.measured_axle_nm, (1500 - 500) / 2, rtol=0.02)


def test_independent_sides_have_no_axle_torque():
    m = model("independent")
    m.commands.motor_enable, m.commands.motor_torque_nm = True, [1500.0, 500.0]
    run(m, 0.5)
    assert m.axle_torque_nm == 0.0 and m.speeds_rad_s[0] > 2 * m.speeds_rad_s[1]


def test_flywheels_engage_only_at_standstill():
    m = model()
    assert m.engage_flywheels([0b001, 0b000])
    assert_allclose([s.plant.inertia_kgm2 for s in m.sides], [22.5, 10.0])
    m.commands.motor_enable, m.commands.motor_torque_nm = True, [100.0, 100.0]
    run(m, 0.1)
    assert not m.engage_flywheels([0b111, 0b111])


def test_sensors_are_noisy_and_seeded():
    noisy = [TwinModel(TwinParameters(seed=s)) for s in (1, 1, 2)]
    for m in noisy:
        m.commands.pressure_pa = [1e6, 1e6]
        run(m, 0.2)
    readings = [m.sides[0].plant.measured_torque for m in noisy]
    assert readings[0] == readings[1] != readings[2]


def test_axle_mode_is_validated():
    with pytest.raises(ValueError, match=r"axle\.mode"):
        Axle(mode="bent")  # type: ignore[arg-type]
    assert dataclasses.replace(Axle(), mode="independent").mode == "independent"
