"""Longitudinal forces: the ground braking force at the adhesion limit, the resistances."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from trackbench.physics import longitudinal
from trackbench.physics.parameters import Vehicle


def test_drag_is_the_si_form_and_the_papers_km_h_form_only_at_its_own_density():
    """F_w = ½·ρ·C_D·A·v²; the paper's C_D·A·v²/21.15 (v in km/h) is it at ρ = 1.226 kg/m³,
    22 % more than with Table 1's ρ = 1 (physics.md §2)."""
    v = Vehicle()
    speed_mps = np.array([0.0, 5.0, 12.3])
    si = longitudinal.wind_resistance(
        v.air_density, v.drag_coefficient, v.frontal_area_m2, speed_mps
    )
    assert_allclose(si, 0.5 * 1.0 * v.drag_coefficient * v.frontal_area_m2 * speed_mps**2)
    papers = v.drag_coefficient * v.frontal_area_m2 * (3.6 * speed_mps) ** 2 / 21.15
    rho = 2 * 3.6**2 / 21.15
    at_rho = longitudinal.wind_resistance(rho, v.drag_coefficient, v.frontal_area_m2, speed_mps)
    assert_allclose(at_rho, papers, rtol=1e-12)
    assert_allclose(papers[1:] / si[1:], 1.2255, rtol=1e-3)


def test_a_brake_force_at_or_beyond_the_adhesion_limit_is_the_limit_and_locks():
    force, locked = longitudinal.ground_brake_force(np.array([1e3, 5e3, 9e3]), 5e3)
    assert_allclose(force, [1e3, 5e3, 5e3])
    assert locked.tolist() == [False, True, True]
