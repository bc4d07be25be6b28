"""Longitudinal forces (physics.md Section 2): ground braking force and driving resistances.

The grade resistance F_i = G·sinα is the along-track part of `ground.gravity_components`.

Magnitudes, positive when they retard the vehicle; floats or numpy arrays, SI units.
"""

from __future__ import annotations

import numpy as np

from trackbench.physics.ground import F


def ground_brake_force(brake_force_n: F, adhesion_limit_n: F) -> tuple[F, F]:
    """(F_b, locked) of one track (Fig. 7): F_b = F_μ = T_μ/r rolling, F_b = φ·N once F_μ ≥ φ·N."""
    locked = np.greater_equal(brake_force_n, adhesion_limit_n)
    return np.where(locked, adhesion_limit_n, brake_force_n), locked


def rolling_resistance(coefficient: F, normal_force_n: F) -> F:
    """F_f = f·(N1 + N2), which is f·m·g·cosα off a lateral slope."""
    return coefficient * normal_force_n


def wind_resistance(air_density: F, drag_coefficient: F, frontal_area_m2: F, speed_mps: F) -> F:
    """F_w = ½·ρ·C_D·A·v², the only drag formula here. The paper's C_D·A·v²/21.15 (v in km/h)
    is this with ρ = 2·3.6²/21.15 = 1.226 kg/m³, not Table 1's ρ = 1.0 (physics.md §2)."""
    return 0.5 * air_density * drag_coefficient * frontal_area_m2 * speed_mps * speed_mps
