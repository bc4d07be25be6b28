"""Vehicle and road parameters: immutable, validated, SI units, every default with its source.

Sources: "Table 1/2" are the paper's tables (Yang et al., Machines 2022, 10(4), 224); "assumption"
defaults are documented in docs/model.md and ../shared/design/physics.md ("Symbols and defaults").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Literal

from trackbench.physics.validation import (
    finite,
    non_negative,
    pair,
    positive,
    require,
)

GRAVITY_MPS2 = 9.81  # standard value used throughout the paper
MAX_SLOPE_DEG = 45.0  # slopes at or beyond this are outside any braking test on a bench

RoadKind = Literal["horizontal", "longitudinal", "lateral", "combined"]


@dataclass(frozen=True, slots=True)
class Vehicle:
    """The tracked vehicle. Side 1 is the low-adhesion track, side 2 the high-adhesion track."""

    mass_kg: float = 30_000.0  # Table 1
    wheel_radius_m: float = 0.31  # Table 1, drive-wheel (sprocket) radius
    frontal_area_m2: float = 4.6  # Table 1
    air_density: float = 1.0  # Table 1, N·s²/m⁴
    reducer_ratio: float = 3.8  # Table 1, side reducer i_r (spindle : wheel)
    track_length_m: float = 4.0  # assumption: ground-contact length L of a 30 t class vehicle
    track_gauge_m: float = 2.6  # assumption: track centre distance B
    cg_height_m: float = 1.0  # assumption: h_g
    cg_offset_m: float = 0.0  # assumption: the paper's e along the track, rearward positive
    cg_lateral_offset_m: float = 0.0  # assumption: the paper's e across, towards side 1 positive
    yaw_inertia_kgm2: float | None = None  # assumption: None means m·(L² + B²)/12 (a box)
    lateral_resistance: tuple[float, float] = (0.15, 0.25)  # assumption: μ1, μ2 (physics.md)
    rolling_resistance: float = 0.05  # assumption: f
    drag_coefficient: float = 1.0  # assumption: C_D
    wheel_inertia_kgm2: float = 25.0  # assumption: sprocket + hub + reflected drivetrain, at wheel
    gravity_mps2: float = GRAVITY_MPS2

    def __post_init__(self) -> None:
        for name in (
            "mass_kg",
            "wheel_radius_m",
            "frontal_area_m2",
            "air_density",
            "reducer_ratio",
            "track_length_m",
            "track_gauge_m",
            "cg_height_m",
            "wheel_inertia_kgm2",
            "gravity_mps2",
        ):
            positive(name, getattr(self, name))
        non_negative("rolling_resistance", self.rolling_resistance)
        non_negative("drag_coefficient", self.drag_coefficient)
        for name in ("cg_offset_m", "cg_lateral_offset_m"):
            require(finite(getattr(self, name)), name, "a finite number", getattr(self, name))
        if self.yaw_inertia_kgm2 is not None:
            positive("yaw_inertia_kgm2", self.yaw_inertia_kgm2)
        mu = pair("lateral_resistance", self.lateral_resistance)
        require(
            all(0 < m <= 1.5 for m in mu),
            "lateral_resistance",
            "two coefficients in (0, 1.5]",
            list(self.lateral_resistance),
        )
        object.__setattr__(self, "lateral_resistance", mu)

    @property
    def weight_n(self) -> float:
        """G = m·g."""
        return self.mass_kg * self.gravity_mps2

    @property
    def yaw_inertia(self) -> float:
        """J about the vertical axis: the given value, or m·(L² + B²)/12 (physics.md assumption)."""
        if self.yaw_inertia_kgm2 is not None:
            return self.yaw_inertia_kgm2
        L, B = self.track_length_m, self.track_gauge_m
        return self.mass_kg * (L * L + B * B) / 12.0

    @property
    def wheel_equivalent_inertia(self) -> float:
        """J_eq of one drive wheel at the wheel: half the mass at radius r plus its own inertia."""
        r = self.wheel_radius_m
        return 0.5 * self.mass_kg * r * r + self.wheel_inertia_kgm2

    @property
    def spindle_equivalent_inertia(self) -> float:
        """J_eq reflected to the bench spindle (motor side of the side reducer): J_eq / i_r²."""
        return self.wheel_equivalent_inertia / self.reducer_ratio**2

    def replace(self, **changes: object) -> Vehicle:
        """A validated copy with some fields changed."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return Vehicle(**values)


@dataclass(frozen=True, slots=True)
class Road:
    """A mu-split road: adhesion per side and the slope under the vehicle.

    α is the longitudinal slope (positive uphill: the rear of the track is loaded), β the lateral
    slope (positive: side 1 is the lower side). Both together are a combined slope.
    """

    phi: tuple[float, float] = (0.45, 0.8)  # Table 2: φ1 (left, low) and φ2 (right, high)
    alpha_deg: float = 0.0  # Table 2 horizontal road
    beta_deg: float = 0.0  # Table 2 horizontal road
    kind: RoadKind = field(init=False)

    def __post_init__(self) -> None:
        phi = pair("phi", self.phi)
        require(all(0 < p <= 1.5 for p in phi), "phi", "φ1 and φ2 in (0, 1.5]", list(phi))
        require(
            phi[0] <= phi[1],
            "phi",
            "φ1 ≤ φ2 (side 1 is the low-adhesion side; swap the sides to relabel)",
            list(phi),
        )
        for name in ("alpha_deg", "beta_deg"):
            value = getattr(self, name)
            require(
                finite(value) and abs(value) < MAX_SLOPE_DEG,
                name,
                f"a slope in degrees with magnitude below {MAX_SLOPE_DEG:g}",
                value,
            )
        object.__setattr__(self, "phi", phi)
        object.__setattr__(self, "kind", road_kind(self.alpha_deg, self.beta_deg))

    @property
    def alpha(self) -> float:
        """Longitudinal slope α in radians."""
        return math.radians(self.alpha_deg)

    @property
    def beta(self) -> float:
        """Lateral slope β in radians."""
        return math.radians(self.beta_deg)


def road_kind(alpha_deg: float, beta_deg: float) -> RoadKind:
    """The paper's road classes (Section 3), plus `combined` for α and β together."""
    if alpha_deg == 0 and beta_deg == 0:
        return "horizontal"
    if beta_deg == 0:
        return "longitudinal"
    if alpha_deg == 0:
        return "lateral"
    return "combined"


#: The three mu-split roads of the paper's Table 2.
TABLE2_ROADS: dict[str, Road] = {
    "horizontal": Road(alpha_deg=0.0, beta_deg=0.0),
    "longitudinal": Road(alpha_deg=10.0, beta_deg=0.0),
    "lateral": Road(alpha_deg=0.0, beta_deg=10.0),
}
