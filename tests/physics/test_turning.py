"""R and T_d against the paper's own equations solved as a linear system (physics.md §3)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from trackbench.physics import turning

m, J, B, r = 30_000.0, 55_900.0, 2.6, 0.31


def solve_paper_equations(F1: float, F2: float, M: float) -> tuple[float, float, float]:
    """Unknowns a, a1, a2, F_d, ψ̈ from the paper's (10), (11), (15), (17); returns (T_d, ψ̈, a).

    a1 = a − ψ̈·B/2, a2 = a + ψ̈·B/2 (a = R·ψ̈); F1 + F_d = m·a1/2; F2 − F_d = m·a2/2;
    F1 + F2 = m·a; (F2 − F1)·B/2 − M = J·ψ̈.
    """
    psi_dd = ((F2 - F1) * B / 2 - M) / J
    A = np.array(
        [
            [1.0, -1.0, 0.0, 0.0],  # a − a1 = ψ̈·B/2
            [1.0, 0.0, -1.0, 0.0],  # a − a2 = −ψ̈·B/2
            [0.0, -m / 2, 0.0, 1.0],  # F_d − m·a1/2 = −F1
            [0.0, 0.0, -m / 2, -1.0],  # −F_d − m·a2/2 = −F2
        ]
    )
    rhs = np.array([psi_dd * B / 2, -psi_dd * B / 2, -F1, -F2])
    a, _, _, F_d = np.linalg.lstsq(A, rhs, rcond=None)[0]
    return F_d * r, psi_dd, a


forces = st.floats(1e3, 2e5)


@settings(max_examples=100, deadline=None)
@given(F1=forces, F2=forces, M=st.floats(0.0, 1e5))
def test_transfer_torque_and_radius_solve_the_papers_equations(F1, F2, M):
    yaw_acc = turning.yaw_acceleration(F1, F2, M, M, J, B)
    T_d = turning.transfer_torque(F1, F2, m, yaw_acc, B, r)
    R = turning.instantaneous_radius(F1, F2, m, yaw_acc)
    if abs((F2 - F1) * B / 2) > M:
        expected_T_d, psi_dd, a = solve_paper_equations(F1, F2, math.copysign(M, F2 - F1))
        assert_allclose(yaw_acc, psi_dd, rtol=1e-12)
        assert_allclose(T_d, expected_T_d, rtol=1e-9, atol=1e-6)
        assert_allclose(R, a / psi_dd, rtol=1e-9)
        # physics.md's closed forms, with B/(4R) (errata 3)
        assert_allclose(
            R, math.copysign(J * (F1 + F2) / (m * (abs(F2 - F1) * B / 2 - M)), F2 - F1), rtol=1e-12
        )
        assert_allclose(T_d, r * ((F2 - F1) / 2 - B * (F1 + F2) / (4 * R)), rtol=1e-9, atol=1e-6)
    else:
        assert yaw_acc == 0.0 and math.isinf(R)
        assert_allclose(T_d, r * (F2 - F1) / 2, rtol=1e-15)


def test_equal_forces_keep_the_vehicle_straight_without_transfer_torque():
    yaw_acc = turning.yaw_acceleration(5e4, 5e4, 0.0, 0.0, J, B)
    assert yaw_acc == 0.0
    assert math.isinf(turning.instantaneous_radius(5e4, 5e4, m, yaw_acc))
    assert turning.transfer_torque(5e4, 5e4, m, yaw_acc, B, r) == 0.0


def test_turn_towards_side_2_has_positive_radius_and_mirror_negative():
    yaw = turning.yaw_acceleration(4e4, 1.2e5, 5e4, 5e4, J, B)
    mirror = turning.yaw_acceleration(1.2e5, 4e4, 5e4, 5e4, J, B)
    R = turning.instantaneous_radius(4e4, 1.2e5, m, yaw)
    assert R > 0
    assert_allclose(turning.instantaneous_radius(1.2e5, 4e4, m, mirror), -R)
    assert_allclose(
        turning.transfer_torque(1.2e5, 4e4, m, mirror, B, r),
        -turning.transfer_torque(4e4, 1.2e5, m, yaw, B, r),
    )


def test_a_negative_resistance_yaws_the_vehicle_its_way_against_a_small_brake_moment():
    """On a combined slope M_μβ towards side 1 is negative (−566 N·m at α = β = 10°): the vehicle
    yaws towards side 1 by the net moment, whatever the sign of a smaller brake moment."""
    resist2, resist1 = 18_948.7, -565.8
    for F1, F2 in ((5e4, 5e4), (5e4, 5e4 + 400.0), (5e4 + 400.0, 5e4)):
        moment = (F2 - F1) * B / 2
        yaw_acc = turning.yaw_acceleration(F1, F2, resist2, resist1, J, B)
        assert_allclose(yaw_acc, (moment + resist1) / J, rtol=1e-12)  # J·ψ̈ = M_z − (−1)·M_1
        assert yaw_acc < 0.0
    # a brake moment beyond its resistance towards side 2 wins
    yaw_acc = turning.yaw_acceleration(5e4, 5e4 + 2e4, resist2, resist1, J, B)
    assert_allclose(yaw_acc, (2e4 * B / 2 - resist2) / J, rtol=1e-12)


def test_resultant_forces_share_each_resistance_half_and_half():
    F1, F2 = turning.resultant_forces(1000.0, 3000.0, 200.0, 100.0, 50.0)
    assert (F1, F2) == (1175.0, 3175.0)
