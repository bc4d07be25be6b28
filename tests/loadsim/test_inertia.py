"""Mixed inertia T_m = (J/J_veh − 1)·T_bem − M0 and the flywheel selector's worked example."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from trackbench.loadsim import Bench, mixed_inertia_torque, select_flywheels
from trackbench.physics import Vehicle

J_VEH = Vehicle().spindle_equivalent_inertia  # 101.56 kg·m²


def test_motor_supplies_only_friction_at_equal_inertia():
    assert_allclose(mixed_inertia_torque(J_VEH, J_VEH, -4000.0, -35.0), 35.0)


def test_motor_drives_with_less_inertia_and_brakes_with_more():
    lighter = mixed_inertia_torque(80.0, 100.0, -4000.0, 0.0)
    heavier = mixed_inertia_torque(120.0, 100.0, -4000.0, 0.0)
    assert_allclose([lighter, heavier], [800.0, -800.0])  # (0.8 − 1)·(−4000), (1.2 − 1)·(−4000)


def test_resistance_is_scaled_by_the_inertia_ratio():
    # T_m = J·(T + R)/J_veh − T − M0
    assert_allclose(mixed_inertia_torque(50.0, 100.0, -1000.0, -20.0, -600.0), 220.0)


def test_selector_worked_example_resistances_favour_a_lighter_set():
    """Braking at 4 and 2 kN·m with R = −600 N·m and M0 = −35 N·m on the default bench.

    T_m(J) = (J/J_veh − 1)·T + (J/J_veh)·R − M0; at T = −4000: 4035 − 45.29·J, zero at
    J = 89.1 kg·m². J = 97.5 (all flywheels, nearest the vehicle's 101.6) needs 381 N·m at
    4 kN·m and 461 N·m at 2 kN·m; J = 85 (25 + 50) needs 185 and 141 N·m: the resistance the
    motor must add anyway makes the lighter set better.
    """
    t = np.array([-4000.0, -2000.0])
    choice = select_flywheels(Bench(), J_VEH, t, np.full(2, -600.0), np.full(2, -35.0))
    assert choice.engaged == (False, True, True)
    assert_allclose(choice.inertia_kgm2, 85.0)
    expected = max(abs((85.0 / J_VEH - 1.0) * x - 600.0 * 85.0 / J_VEH + 35.0) for x in t)
    assert_allclose(choice.peak_motor_torque_nm, expected)
    assert_allclose(choice.peak_motor_torque_nm, 185.0, atol=1.0)
    assert_allclose(choice.candidates[1], (97.5, 461.0), atol=1.0)
    assert len(choice.candidates) == 8 and choice.within_motor_limit
    assert "J = 85 kg·m²" in choice.reason and "next best J = 97.5" in choice.reason
