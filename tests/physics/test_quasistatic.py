"""The quasi-static state: the paper's cases, model range, vectorised = scalar."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from trackbench.physics import TABLE2_ROADS, Road, Vehicle, evaluate, evaluate_states
from trackbench.physics.quasistatic import LOCK_BOTH, LOCK_SIDE1, LOCK_SIDE2

V = Vehicle()
G = V.weight_n


def test_equal_adhesion_on_a_horizontal_road_gives_no_transfer_torque_and_no_turn():
    for forces in ((5e4, 5e4), (2e5, 2e5)):  # both rolling, both locked
        q = evaluate(V, Road(phi=(0.6, 0.6)), forces, 10.0)
        assert float(q.transfer_torque) == 0.0
        assert math.isinf(float(q.radius))
        assert int(q.lock_first) == LOCK_BOTH


def test_horizontal_steering_moment_is_the_corrected_closed_form():
    q = evaluate(V, TABLE2_ROADS["horizontal"], (1e4, 1e4), 0.0)
    assert_allclose(q.steering_moment, (0.15 + 0.25) * G * 4.0 / 8)  # not /4: errata 1
    assert_allclose(q.steering_moment_total, q.steering_moment)


def test_locking_follows_the_adhesion_limit():
    q = evaluate(V, TABLE2_ROADS["horizontal"], (1e5, 1e5), 0.0)
    assert bool(q.locked1) and not bool(q.locked2)
    assert_allclose(q.ground_brake1, 0.45 * G / 2)
    assert_allclose(q.ground_brake2, 1e5)
    # the locked side brakes less: the vehicle is pulled towards side 2 with T_d > 0
    assert float(q.transfer_torque) > 0


def test_yaw_when_the_moment_beats_the_steering_resistance():
    v = V.replace(lateral_resistance=(0.05, 0.08))
    q = evaluate(v, TABLE2_ROADS["horizontal"], (1e5, 1e5), 10.0)
    F1, F2 = float(q.resultant1), float(q.resultant2)
    M = (0.05 + 0.08) * G * 4.0 / 8
    assert (F2 - F1) * 2.6 / 2 > M
    assert_allclose(q.radius, v.yaw_inertia * (F1 + F2) / (v.mass_kg * ((F2 - F1) * 1.3 - M)))


def test_on_a_combined_slope_a_negative_resistance_turns_the_vehicle_towards_side_1():
    """α = β = 10°: M_μβ towards side 1 is −566 N·m, so even brakes yaw the vehicle towards
    side 1 (ψ̈ < 0, R < 0) by exactly that moment; before issue 14 it kept straight."""
    road = Road(phi=(0.7, 0.7), alpha_deg=10.0, beta_deg=10.0)
    q = evaluate(V, road, (5e4, 5e4), 10.0)
    assert float(q.steering_moment_total) < 0.0  # the resistance of the turn it takes
    assert_allclose(q.yaw_acceleration, float(q.steering_moment_total) / V.yaw_inertia)
    assert float(q.radius) < 0.0


BETA_STAR_DEG = math.degrees(math.atan(2.6 / (2 * 1.0) * (0.8 - 0.45) / (0.8 + 0.45)))


@pytest.mark.parametrize(
    ("beta_deg", "expected"),
    [
        (10.0, LOCK_SIDE1),
        (BETA_STAR_DEG - 0.01, LOCK_SIDE1),
        (BETA_STAR_DEG, LOCK_BOTH),
        (BETA_STAR_DEG + 0.01, LOCK_SIDE2),
        (25.0, LOCK_SIDE2),
    ],
)
def test_which_side_locks_first_on_a_lateral_slope(beta_deg, expected):
    """β < β*: the lower side 1; β = β*: both at once; β > β*: the upper side 2 (paper eq. 44)."""
    q = evaluate(V, Road(beta_deg=beta_deg), (0.0, 0.0), 0.0)
    assert_allclose(math.degrees(float(q.beta_critical)), BETA_STAR_DEG, rtol=1e-14)
    assert int(q.lock_first) == expected


def test_model_range_flags_and_undefined_quantities():
    sliding = evaluate(V, Road(beta_deg=30), (0.0, 0.0), 0.0)
    assert bool(sliding.lateral_sliding)
    assert math.isnan(float(sliding.lam)) and math.isnan(float(sliding.transfer_torque))
    assert not math.isnan(float(sliding.normal_load1))

    steep = evaluate(V, Road(alpha_deg=40), (0.0, 0.0), 0.0)
    assert bool(steep.partial_contact) and float(steep.x0) > 4.0 / 6
    assert math.isnan(float(steep.steering_moment))

    tall = evaluate(V.replace(cg_height_m=2.0), Road(beta_deg=44), (0.0, 0.0), 0.0)
    assert bool(tall.rollover) and math.isnan(float(tall.normal_load2))


def test_vectorised_evaluation_equals_the_scalar_one():
    rng = np.random.default_rng(7)
    n = 200
    phi1 = rng.uniform(0.1, 0.6, n)
    phi2 = phi1 + rng.uniform(0.0, 0.6, n)
    alpha = np.radians(rng.uniform(-12, 12, n))
    beta = np.radians(rng.uniform(-12, 12, n))
    f1, f2, v = rng.uniform(0, 1.5e5, n), rng.uniform(0, 1.5e5, n), rng.uniform(0, 20, n)
    many = evaluate_states(V, phi1, phi2, alpha, beta, f1, f2, v)
    for k in range(0, n, 17):
        one = evaluate(
            V,
            Road((phi1[k], phi2[k]), math.degrees(alpha[k]), math.degrees(beta[k])),
            (f1[k], f2[k]),
            v[k],
        )
        for name in ("lam", "steering_moment_total", "radius", "transfer_torque", "resultant1"):
            assert_allclose(getattr(many, name)[k], getattr(one, name), rtol=1e-12)
