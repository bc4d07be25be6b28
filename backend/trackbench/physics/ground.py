"""Track–ground forces on a mu-split road (physics.md Section 3), closed forms.

Every function takes floats or numpy arrays (broadcast together) in SI units and returns the same.
Coordinates: x runs along each track from −L/2 (front) to +L/2 (rear); side 1 is the low-adhesion
track and, on a lateral slope with β > 0, the lower one. A turn towards side 2 is positive (s = +1).

The load on track i is linear, q_i(x) = (N_i/L)·(1 + 12·x0·x/L²); the turning centre sits at x = λ
(signed here; the contract reports |λ|). Derivations and departures from the paper: docs/model.md.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
# float or array in, same out: the closed forms serve the scalar contract and the vectorised path.
F = Any


def gravity_components(weight_n: F, alpha_rad: F, beta_rad: F) -> tuple[F, F, F]:
    """G in the vehicle frame: (normal G·cosα·cosβ, grade G·sinα, towards side 1 G·cosα·sinβ).

    The along-track part is the paper's grade resistance F_i = G·sinα, retarding uphill.
    """
    ca = np.cos(alpha_rad)
    return (
        weight_n * ca * np.cos(beta_rad),
        weight_n * np.sin(alpha_rad),
        weight_n * ca * np.sin(beta_rad),
    )


def pressure_centre_offsets(
    cg_height_m: F,
    cg_offset_m: F,
    cg_lateral_offset_m: F,
    normal_n: F,
    grade_n: F,
    lateral_n: F,
) -> tuple[F, F]:
    """(x0, y0) from the moment balance of gravity's components about the pressure centre.

    x0 = h_g·G_x/G_z + e = h_g·tanα/cosβ + e (rearward), y0 = h_g·G_y/G_z + e_lat = h_g·tanβ + e_lat
    (towards side 1); on the paper's roads (β = 0 or α = 0) its x0 = h_g·tanα + e and
    y0 = h_g·tanβ + e. Taking the components of `gravity_components` saves the trigonometry.
    """
    lever = cg_height_m / normal_n
    return lever * grade_n + cg_offset_m, lever * lateral_n + cg_lateral_offset_m


def normal_loads(normal_force_n: F, y0_m: F, track_gauge_m: F) -> tuple[F, F]:
    """(N1, N2) = G·cosα·cosβ·(½ ± y0/B): side 1 (lower on a lateral slope) carries more."""
    share = y0_m / track_gauge_m
    return normal_force_n * (0.5 + share), normal_force_n * (0.5 - share)


def normal_load_per_length(x_m: F, normal_load_n: F, x0_m: F, track_length_m: F) -> F:
    """q(x) = (N/L)·(1 + 12·x0·x/L²): the trapezoid whose centroid is at x0 (N/m)."""
    L = track_length_m
    return normal_load_n / L * (1.0 + 12.0 * x0_m * x_m / (L * L))


def adhesion_limits(phi1: F, phi2: F, N1: F, N2: F) -> tuple[F, F]:
    """(F_φ1, F_φ2) = (φ1·N1, φ2·N2): the largest ground braking force of each track."""
    return phi1 * N1, phi2 * N2


def critical_lateral_slope(
    phi1: F, phi2: F, cg_height_m: F, track_gauge_m: F, cg_lateral_offset_m: F = 0.0
) -> F:
    """β* where F_φ1 = F_φ2: tanβ* = (B/2·(φ2 − φ1)/(φ2 + φ1) − e_lat)/h_g (radians).

    Below β* the lower side (1) locks first, above it the upper side (2); with e_lat = 0 this is
    the paper's β* = arctan(B/(2·h_g)·(φ2 − φ1)/(φ2 + φ1)).
    """
    y0_equal = 0.5 * track_gauge_m * (phi2 - phi1) / (phi2 + phi1)
    return np.arctan((y0_equal - cg_lateral_offset_m) / cg_height_m)


def turning_centre_offset(
    x0_m: F, lateral_force_n: F, lateral_capacity_n: F, turn_sign: F, track_length_m: F
) -> F:
    """Signed λ from the lateral balance Σμ_i·(∫_λ^{L/2} q_i − ∫_{−L/2}^{λ} q_i) = s·F_lat.

    With W = Σμ_i·N_i the balance reads (W/L)·(3·x0 − 2λ − 12·x0·λ²/L²) = s·F_lat, a quadratic
    k·λ² + 2λ − c = 0 with k = 12·x0/L², c = 3·x0 − s·F_lat·L/W. Its root in (−L/2, L/2) is
    λ = c / (1 + sqrt(1 + k·c)), free of cancellation as x0 → 0. Special cases: the paper's
    longitudinal slope (F_lat = 0) gives λ² + L²/(6·x0)·λ − L²/4 = 0, its lateral slope (x0 = 0)
    gives |λ| = F_lat·L/(2·W). Outside the model's range (|F_lat| ≥ W) the result is NaN.
    """
    L = track_length_m
    c = 3.0 * x0_m - turn_sign * lateral_force_n * L / lateral_capacity_n
    disc = 1.0 + 12.0 * x0_m / (L * L) * c
    with np.errstate(invalid="ignore"):
        return c / (1.0 + np.sqrt(disc))


def track_steering_moment(mu: F, normal_load_n: F, x0_m: F, lam_m: F, track_length_m: F) -> F:
    """M_i = μ_i·∫ q_i(x)·|x − λ| dx = μ_i·N_i·(L/4)·(1 + 4λ²/L² − 12·λ·x0/L² + 16·λ³·x0/L⁴).

    Uniform load (x0 = 0): μ_i·N_i·(L/4)·(1 + 4λ²/L²); horizontal (λ = 0): μ_i·N_i·L/4, Wong's.
    """
    L2 = track_length_m * track_length_m
    lam2 = lam_m * lam_m
    shape = (
        1.0 + 4.0 * lam2 / L2 - 12.0 * lam_m * x0_m / L2 + 16.0 * lam2 * lam_m * x0_m / (L2 * L2)
    )
    return mu * normal_load_n * 0.25 * track_length_m * shape


def net_steering_moment(
    steering_moment_nm: F, lateral_force_n: F, turn_sign: F, cg_offset_m: F, lam_m: F
) -> F:
    """M_μβ = M_μ − s·F_lat·(x_cg − λ): the lateral pull of gravity at the CG helps the turn.

    The ground's lateral forces balance F_lat, so the moment is the same about any point; about
    the turning centre the gravity arm is x_cg − λ. On the paper's lateral slope (x_cg = 0,
    λ = −s·F_lat·L/(2W)) this is M_μ − G·sinβ·|λ| = Σμ_i·N_i·(L/4)·(1 − 4λ²/L²).
    """
    return steering_moment_nm - turn_sign * lateral_force_n * (cg_offset_m - lam_m)
