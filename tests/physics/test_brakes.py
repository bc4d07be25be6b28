"""Braking system: retarder curve, mechanical gain, blending, per-source ratios, pressure lag."""

from __future__ import annotations

import math

import pytest
from numpy.testing import assert_allclose

from trackbench.physics import BrakeSystem, ParameterError, PressureLag, Vehicle
from trackbench.physics import brakes as brk
from trackbench.physics.quasistatic import road_loads

RPM = 2 * math.pi / 60


def test_retarder_curve_peaks_at_its_critical_speed():
    b = BrakeSystem()
    peak = b.retarder_peak_torque_nm
    assert brk.retarder_torque(b, 0.0) == 0.0
    assert_allclose(brk.retarder_torque(b, 800 * RPM), peak)
    for n in (300, 600, 1000, 1500):
        assert brk.retarder_torque(b, n * RPM) < peak
    x = 1500 / 800
    assert_allclose(brk.retarder_torque(b, 1500 * RPM), peak * 2 * x / (1 + x * x))
    assert_allclose(
        brk.retarder_torque(b, 1500 * RPM, excitation=0.5), 0.5 * brk.retarder_torque(b, 1500 * RPM)
    )


def test_mechanical_gain_is_two_pads_times_pistons():
    b = BrakeSystem()
    expected = 2 * 0.4 * math.pi * 0.05**2 * 0.2 * 2  # N·m/Pa
    assert_allclose(b.mechanical_gain_nm_per_pa, expected)
    assert_allclose(brk.mechanical_torque(b, 1e6), 2513.27, rtol=1e-5)
    assert brk.mechanical_torque(b, -5.0) == 0.0


def test_default_gain_locks_side_1_inside_the_papers_range_and_never_side_2():
    """physics.md §2: side 1 should lock within 1–3 MPa, side 2 not (mechanical alone)."""
    v, b = Vehicle(), BrakeSystem()
    loads = road_loads(v, 0.0, 0.0)
    limit_spindle = [
        phi * float(n) * v.wheel_radius_m / v.reducer_ratio
        for phi, n in ((0.45, loads.normal_load1), (0.8, loads.normal_load2))
    ]
    lock_pressure_mpa = [t / b.mechanical_gain_nm_per_pa / 1e6 for t in limit_spindle]
    assert 1.0 < lock_pressure_mpa[0] < 3.0
    assert lock_pressure_mpa[1] > 3.0
    assert_allclose(limit_spindle, [5402.0, 9603.0], rtol=1e-3)  # physics.md: ≈ 5.4 and 9.6 kN·m


@pytest.mark.parametrize(
    ("rpm", "expected"),
    [
        (1500, (True, False)),
        (1000.1, (True, False)),
        (1000, (True, True)),
        (700, (True, True)),
        (500, (True, True)),
        (499.9, (False, True)),
        (0, (False, True)),
    ],
)
def test_blending_follows_the_papers_thresholds(rpm, expected):
    assert brk.blending(BrakeSystem(), rpm * RPM) == expected


def test_blending_thresholds_are_parameters():
    b = BrakeSystem(retarder_only_above_rpm=1200, mechanical_only_below_rpm=300)
    assert brk.blending(b, 1100 * RPM) == (True, True)
    assert brk.blending(b, 400 * RPM) == (True, True)
    with pytest.raises(ParameterError, match="mechanical_only_below_rpm"):
        BrakeSystem(retarder_only_above_rpm=400, mechanical_only_below_rpm=500)


def test_each_source_has_its_own_ratio_to_the_wheel():
    bracketed = BrakeSystem()
    assert_allclose(brk.wheel_brake_torque(bracketed, 100.0, 200.0, 300.0), 3.8 * 600.0)
    unbracketed = BrakeSystem(mechanical_ratio=1.0, motor_ratio=1.0)  # i_r·T_bh + T_bmec + T_m
    assert_allclose(brk.wheel_brake_torque(unbracketed, 100.0, 200.0, 300.0), 380.0 + 500.0)


def test_pressure_lag_is_exact_and_independent_of_the_step():
    for dt in (1e-4, 1e-3, 0.01):
        lag = PressureLag(0.1)
        steps = round(0.25 / dt)
        for _ in range(steps):
            lag.step(2e6, dt)
        assert_allclose(lag.pressure_pa, 2e6 * (1 - math.exp(-0.25 / 0.1)), rtol=1e-9)


@pytest.mark.parametrize("field", ["pad_friction", "pressure_time_constant_s", "retarder_ratio"])
def test_brake_parameters_are_validated(field):
    with pytest.raises(ParameterError, match=field):
        BrakeSystem(**{field: 0.0})


def test_a_runs_blending_thresholds_replace_the_defaults_and_are_checked():
    brakes = brk.with_blending({"retarder_only_above_rpm": 1200.0})
    assert (brakes.retarder_only_above_rpm, brakes.mechanical_only_below_rpm) == (1200.0, 500.0)
    assert brk.with_blending({}) == brk.BrakeSystem()
    with pytest.raises(ParameterError, match="mechanical_only_below_rpm"):
        brk.with_blending({"retarder_only_above_rpm": 400.0})
