"""Numerical integration of the track load distributions: the reference for the closed forms.

These evaluate physics.md's definitions directly — the lateral balance
Σμ_i·(∫_λ^{L/2} q_i dx − ∫_{−L/2}^{λ} q_i dx) = s·F_lat and the moments M_i = μ_i·∫ q_i·|x − λ| dx —
by adaptive quadrature (scipy.integrate.quad) and root finding (scipy.optimize.brentq), for any
load distribution q(x). The closed forms in `ground` must agree with them (tests, and `make bench`:
1e-9 relative); they also solve cases no closed form covers, such as a measured load distribution.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from scipy import integrate, optimize

LoadDistribution = Callable[[float], float]  # q(x) in N/m, x from −L/2 (front) to +L/2 (rear)

_EPS = 1e-13  # relative accuracy asked of every integral


def _quad(f: LoadDistribution, a: float, b: float) -> float:
    # an absolute floor scaled to the integrand, so that integrals which are 0 converge too
    scale = (b - a) * max(abs(f(a)), abs(f(0.5 * (a + b))), abs(f(b)))
    value, _ = integrate.quad(f, a, b, epsabs=_EPS * scale, epsrel=_EPS, limit=200)
    return float(value)


def load_integral(q: LoadDistribution, track_length_m: float) -> float:
    """∫ q dx over the track: its normal load N (N)."""
    half = 0.5 * track_length_m
    return _quad(q, -half, half)


def load_centroid(q: LoadDistribution, track_length_m: float) -> float:
    """∫ x·q dx / ∫ q dx: the pressure centre x0 (m)."""
    half = 0.5 * track_length_m
    return _quad(lambda x: x * q(x), -half, half) / load_integral(q, track_length_m)


def lateral_balance(
    lam_m: float, loads: Sequence[tuple[float, LoadDistribution]], track_length_m: float
) -> float:
    """Σμ_i·(∫_λ^{L/2} q_i − ∫_{−L/2}^{λ} q_i): the net lateral ground force of a turn about λ."""
    half = 0.5 * track_length_m
    return sum(mu * (_quad(q, lam_m, half) - _quad(q, -half, lam_m)) for mu, q in loads)


def solve_turning_centre(
    loads: Sequence[tuple[float, LoadDistribution]],
    lateral_force_n: float,
    turn_sign: float,
    track_length_m: float,
) -> float:
    """λ with lateral_balance(λ) = s·F_lat, by brentq on (−L/2, L/2); ValueError if none.

    The balance decreases monotonically in λ (its derivative is −2·Σμ_i·q_i(λ) < 0 while the
    track is loaded), so a root exists exactly when |F_lat| < Σμ_i·N_i.
    """
    half = 0.5 * track_length_m

    def residual(lam: float) -> float:
        return lateral_balance(lam, loads, track_length_m) - turn_sign * lateral_force_n

    if residual(-half) * residual(half) > 0:
        raise ValueError("no turning centre on the track: the lateral force exceeds Σμ·N")
    return float(optimize.brentq(residual, -half, half, xtol=1e-15, rtol=1e-15, maxiter=200))


def steering_moment(
    loads: Sequence[tuple[float, LoadDistribution]], lam_m: float, track_length_m: float
) -> float:
    """M_μ = Σμ_i·∫ q_i(x)·|x − λ| dx, split at λ so quadrature sees smooth integrands."""
    half = 0.5 * track_length_m
    total = 0.0
    for mu, q in loads:

        def lever(x: float, q: LoadDistribution = q) -> float:
            return q(x) * abs(x - lam_m)

        total += mu * (_quad(lever, -half, lam_m) + _quad(lever, lam_m, half))
    return total
