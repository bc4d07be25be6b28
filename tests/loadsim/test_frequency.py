"""G_1/G_em of each discrete loop: exact at low frequency, and the bandwidths it gives."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from trackbench.loadsim import VARIANTS, Bench, design
from trackbench.loadsim.frequency import bandwidth_hz, response
from trackbench.physics import Vehicle

J_VEH = Vehicle().spindle_equivalent_inertia


@pytest.mark.parametrize("variant", VARIANTS)
def test_every_variant_reproduces_the_vehicle_at_low_frequency(variant):
    r = response(design(Bench(), 85.0), J_VEH, variant, np.array([1e-3, 0.1]))
    assert_allclose(r, [1.0, 1.0], atol=2e-3)


def test_bandwidths_at_the_selected_flywheels_and_without():
    """Measured at the defaults (docs/load-simulation.md): (d) is the widest in both cases."""
    mixed = {v: bandwidth_hz(design(Bench(), 85.0), J_VEH, v) for v in VARIANTS}
    motor = {v: bandwidth_hz(design(Bench(), 10.0), J_VEH, v) for v in VARIANTS}
    assert_allclose([mixed[v] for v in VARIANTS], [6.96, 2.06, 11.17, 29.27], rtol=0.02)
    assert_allclose([motor[v] for v in VARIANTS], [0.65, 2.34, 3.38, 3.81], rtol=0.02)
    assert max(mixed, key=mixed.__getitem__) == "d" == max(motor, key=motor.__getitem__)
