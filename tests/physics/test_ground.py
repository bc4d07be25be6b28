"""Closed forms of the track–ground forces against numerical integration (physics.md §3)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from trackbench.physics import ground, integrals

REL = 1e-9  # issue 2 target: closed forms agree with the integrals to 1e-9 relative

lengths = st.floats(2.0, 6.0)
loads = st.floats(1e4, 3e5)
mus = st.floats(0.05, 1.0)
fractions = st.floats(-0.999, 0.999)  # of the limit of each quantity (x0 ≤ L/6, |λ| < L/2)


def trapezoid(N: float, x0: float, L: float):
    return lambda x: float(ground.normal_load_per_length(x, N, x0, L))


@settings(max_examples=60, deadline=None)
@given(L=lengths, N=loads, fx=fractions)
def test_load_distribution_carries_N_with_its_centroid_at_x0(L, N, fx):
    x0 = fx * L / 6
    q = trapezoid(N, x0, L)
    assert_allclose(integrals.load_integral(q, L), N, rtol=REL)
    assert_allclose(integrals.load_centroid(q, L), x0, rtol=REL, atol=1e-12 * L)
    assert q(-L / 2) >= -1e-9 * N and q(L / 2) >= -1e-9 * N  # whole track loaded


@settings(max_examples=60, deadline=None)
@given(L=lengths, N=loads, mu=mus, fx=fractions, fl=fractions)
def test_track_steering_moment_equals_its_integral(L, N, mu, fx, fl):
    x0, lam = fx * L / 6, fl * L / 2
    closed = ground.track_steering_moment(mu, N, x0, lam, L)
    numeric = integrals.steering_moment([(mu, trapezoid(N, x0, L))], lam, L)
    assert_allclose(closed, numeric, rtol=REL)


@settings(max_examples=60, deadline=None)
@given(
    L=lengths,
    n1=loads,
    n2=loads,
    mu1=mus,
    mu2=mus,
    fx=fractions,
    ff=fractions,
    s=st.sampled_from([1.0, -1.0]),
)
def test_turning_centre_solves_the_lateral_balance(L, n1, n2, mu1, mu2, fx, ff, s):
    """The combined slope: trapezoidal loads and a lateral force together."""
    x0 = fx * L / 6
    capacity = mu1 * n1 + mu2 * n2
    f_lat = ff * capacity
    lam = ground.turning_centre_offset(x0, f_lat, capacity, s, L)
    tracks = [(mu1, trapezoid(n1, x0, L)), (mu2, trapezoid(n2, x0, L))]
    numeric = integrals.solve_turning_centre(tracks, f_lat, s, L)
    assert_allclose(lam, numeric, rtol=REL, atol=REL * L)
    assert abs(lam) < L / 2


def test_longitudinal_turning_centre_is_the_papers_quadratic_root():
    L = 4.0
    for x0 in (1e-9, 0.05, 0.176, 0.5, L / 6):
        lam = ground.turning_centre_offset(x0, 0.0, 1.0, 1.0, L)
        assert_allclose(lam**2 + L**2 / (6 * x0) * lam - L**2 / 4, 0.0, atol=1e-12 * L**2)
        a = L**2 / (12 * x0)
        assert_allclose(lam, (L / 2) ** 2 / (a + math.sqrt(a * a + (L / 2) ** 2)), rtol=1e-14)
        assert 0 < lam < L / 2
    assert ground.turning_centre_offset(0.0, 0.0, 1.0, 1.0, L) == 0.0


def test_lateral_turning_centre_is_the_closed_form_of_physics_md():
    L, B, h, G = 4.0, 2.6, 1.0, 294_300.0
    mu1, mu2 = 0.15, 0.25
    beta = math.radians(10)
    y0 = h * math.tan(beta)
    n1, n2 = ground.normal_loads(G * math.cos(beta), y0, B)
    lam = ground.turning_centre_offset(0.0, G * math.sin(beta), mu1 * n1 + mu2 * n2, -1.0, L)
    expected = L * math.tan(beta) / (2 * (mu1 * (0.5 + y0 / B) + mu2 * (0.5 - y0 / B)))
    assert_allclose(lam, expected, rtol=1e-14)
    # the turn towards the upper side (s = +1) moves the centre forward by the same distance
    lam_up = ground.turning_centre_offset(0.0, G * math.sin(beta), mu1 * n1 + mu2 * n2, 1.0, L)
    assert_allclose(lam_up, -expected, rtol=1e-14)


def test_lateral_net_moment_is_the_papers_K_prime_form():
    L, G, beta, x_cg = 4.0, 294_300.0, math.radians(10), 0.0
    mu1, mu2, n1, n2 = 0.15, 0.25, 160_000.0, 130_000.0
    f_lat = G * math.sin(beta)
    capacity = mu1 * n1 + mu2 * n2
    for s in (1.0, -1.0):
        lam = ground.turning_centre_offset(0.0, f_lat, capacity, s, L)
        m_mu = ground.track_steering_moment(mu1, n1, 0.0, lam, L) + ground.track_steering_moment(
            mu2, n2, 0.0, lam, L
        )
        total = ground.net_steering_moment(m_mu, f_lat, s, x_cg, lam)
        assert_allclose(total, m_mu - f_lat * abs(lam), rtol=1e-13)
        assert_allclose(total, capacity * L / 4 * (1 - 4 * lam**2 / L**2), rtol=1e-13)


def test_horizontal_limit_of_both_sloped_forms():
    """α → 0 and β → 0 give M_μ = (μ1 + μ2)·G·L/8 (physics.md §3, errata 1)."""
    L, G, mu1, mu2 = 4.0, 294_300.0, 0.15, 0.25
    horizontal = (mu1 + mu2) * G * L / 8
    for angle in (1e-6, 1e-9):
        x0 = 1.0 * math.tan(angle)
        lam = ground.turning_centre_offset(x0, 0.0, 1.0, 1.0, L)
        m_long = ground.track_steering_moment(
            mu1, G / 2, x0, lam, L
        ) + ground.track_steering_moment(mu2, G / 2, x0, lam, L)
        assert_allclose(m_long, horizontal, rtol=10 * angle)
        f_lat, capacity = G * math.sin(angle), (mu1 + mu2) * G / 2
        lam = ground.turning_centre_offset(0.0, f_lat, capacity, 1.0, L)
        m_lat = ground.track_steering_moment(
            mu1, G / 2, 0.0, lam, L
        ) + ground.track_steering_moment(mu2, G / 2, 0.0, lam, L)
        assert_allclose(
            ground.net_steering_moment(m_lat, f_lat, 1.0, 0.0, lam), horizontal, rtol=10 * angle
        )


def test_wong_moment_for_equal_resistances():
    """μ1 = μ2 = μ: M_μ = μ·W·L/4 (Wong, Theory of Ground Vehicles, skid steering)."""
    L, W, mu = 4.0, 294_300.0, 0.5
    total = 2 * ground.track_steering_moment(mu, W / 2, 0.0, 0.0, L)
    assert_allclose(total, mu * W * L / 4, rtol=1e-15)


def test_critical_lateral_slope_of_the_defaults_is_20_degrees():
    beta = ground.critical_lateral_slope(0.45, 0.8, 1.0, 2.6)
    assert_allclose(math.degrees(beta), 20.0015, atol=1e-4)
    # at β* the adhesion limits are equal
    y0 = 1.0 * math.tan(beta)
    n1, n2 = ground.normal_loads(1.0, y0, 2.6)
    assert_allclose(0.45 * n1, 0.8 * n2, rtol=1e-14)


def test_pressure_centre_offsets_on_the_papers_roads():
    a, b = math.radians(10), math.radians(7)

    def offsets(alpha: float, beta: float, e: float, e_lat: float) -> tuple[float, float]:
        return ground.pressure_centre_offsets(
            1.0, e, e_lat, *ground.gravity_components(1e5, alpha, beta)
        )

    assert_allclose(offsets(a, 0.0, 0.1, 0.0), (math.tan(a) + 0.1, 0.0))
    assert_allclose(offsets(0.0, a, 0.0, 0.1), (0.0, math.tan(a) + 0.1))
    assert_allclose(offsets(a, b, 0.0, 0.0), (math.tan(a) / math.cos(b), math.tan(b)))


def test_closed_forms_broadcast_over_arrays():
    x0 = np.linspace(-0.6, 0.6, 7)
    lam = ground.turning_centre_offset(x0, 0.0, 1.0, 1.0, 4.0)
    assert lam.shape == (7,)
    assert_allclose(lam[3], 0.0)
    assert np.all(np.sign(lam) == np.sign(x0))
