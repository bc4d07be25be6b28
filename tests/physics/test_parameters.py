"""Parameters: defaults with their sources, immutability, validation naming the field."""

from __future__ import annotations

import dataclasses
import math

import pytest
from numpy.testing import assert_allclose

from trackbench.physics import TABLE2_ROADS, ParameterError, Road, Vehicle


def test_defaults_are_table_1_and_the_documented_assumptions():
    v = Vehicle()
    assert (v.mass_kg, v.wheel_radius_m, v.frontal_area_m2, v.air_density, v.reducer_ratio) == (
        30_000.0,
        0.31,
        4.6,
        1.0,
        3.8,
    )
    assert_allclose(v.yaw_inertia, 30_000 * (4.0**2 + 2.6**2) / 12)
    assert_allclose(0.5 * v.mass_kg * v.wheel_radius_m**2, 1441.5)  # physics.md §2
    assert_allclose(v.spindle_equivalent_inertia, (1441.5 + 25.0) / 3.8**2)


def test_parameters_are_immutable():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Vehicle().mass_kg = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"mass_kg": 0.0}, "mass_kg"),
        ({"track_length_m": -4.0}, "track_length_m"),
        ({"lateral_resistance": (0.1,)}, "lateral_resistance"),
        ({"lateral_resistance": (0.0, 0.2)}, "lateral_resistance"),
        ({"cg_height_m": math.nan}, "cg_height_m"),
        ({"mass_kg": True}, "mass_kg"),
    ],
)
def test_vehicle_rejects_bad_values_naming_the_field(changes, field):
    with pytest.raises(ParameterError) as info:
        Vehicle().replace(**changes)
    assert info.value.field == field


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"phi": (0.8, 0.45)}, "phi"),
        ({"phi": (0.0, 0.8)}, "phi"),
        ({"phi": (0.45, 1.6)}, "phi"),
        ({"alpha_deg": 45.0}, "alpha_deg"),
        ({"beta_deg": -45.0}, "beta_deg"),
    ],
)
def test_road_rejects_bad_values_naming_the_field(kwargs, field):
    with pytest.raises(ParameterError) as info:
        Road(**kwargs)
    assert info.value.field == field


def test_table_2_roads_and_their_kinds():
    assert {k: (r.alpha_deg, r.beta_deg, r.kind) for k, r in TABLE2_ROADS.items()} == {
        "horizontal": (0.0, 0.0, "horizontal"),
        "longitudinal": (10.0, 0.0, "longitudinal"),
        "lateral": (0.0, 10.0, "lateral"),
    }
    assert Road(alpha_deg=5, beta_deg=5).kind == "combined"
    assert Road(phi=(0.6, 0.6)).phi == (0.6, 0.6)  # the symmetric case is valid
