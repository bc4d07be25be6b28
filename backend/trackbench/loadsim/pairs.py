"""The loop bodies of a two-spindle bench as the worker calls them: the `Pair` interface, the
axle layouts, `make_pair` (the body for the bench's axle) and `IndependentPair`. The hard axle's
`AxleLoop` is axle_loop.py's.

**`IndependentPair`**: the same interface around two `SideLoop`s, for a bench whose sides turn
on their own (the twin's `--axle independent`): each side is a `VehicleWheel` (locks on its own)
and the transfer torque is only reported (no shaft carries it).
"""

from __future__ import annotations

import math
from typing import Literal, Protocol

from trackbench.loadsim.axle import Axle
from trackbench.loadsim.axle_loop import SHAFT_MODEL, AxleLoop
from trackbench.loadsim.controllers import Variant, make_controller
from trackbench.loadsim.coupled_vehicle import Turning
from trackbench.loadsim.loop import SideLoop
from trackbench.loadsim.plant import Bench, engaged
from trackbench.loadsim.target import VehicleWheel, WheelTarget
from trackbench.loadsim.tuning import design
from trackbench.physics.parameters import Road, Vehicle
from trackbench.physics.validation import ParameterError

AxleLayout = Literal["rigid", "independent"]
AXLE_LAYOUTS: tuple[AxleLayout, ...] = ("rigid", "independent")


class Pair(Protocol):
    """The loop body of a two-spindle bench, called once per period by the worker."""

    target_speed_left: float
    target_speed_right: float
    transfer_torque_nm: float
    radius_m: float
    locked_left: bool
    locked_right: bool

    def step(
        self,
        torque_left_nm: float,
        torque_right_nm: float,
        speed_left_rad_s: float,
        speed_right_rad_s: float,
        chamber_torque_nm: float,
    ) -> tuple[float, float]: ...


class IndependentPair:
    """Loop body of a bench whose sides turn independently: two `SideLoop`s, one interface."""

    __slots__ = (
        "left",
        "locked_left",
        "locked_right",
        "radius_m",
        "right",
        "target_speed_left",
        "target_speed_right",
        "transfer_torque_nm",
        "turning",
    )

    def __init__(
        self,
        vehicle: Vehicle,
        road: Road,
        bench: Bench,
        variant: Variant,
        speed_rad_s: float,
        period_s: float,
        inertia_kgm2: float | None = None,
    ) -> None:
        """As `AxleLoop`; each side is designed for its own engaged inertia."""
        bench, j = engaged(bench, period_s, inertia_kgm2)
        loops = [
            SideLoop(
                VehicleWheel(WheelTarget.of(vehicle, road, side), speed_rad_s, period_s),
                make_controller(variant, design(bench, j), speed_rad_s),
            )
            for side in (1, 2)
        ]
        self.left, self.right = loops
        self.turning = Turning(vehicle, road)
        self.target_speed_left = self.target_speed_right = speed_rad_s
        self.transfer_torque_nm = 0.0
        self.radius_m = math.inf
        self.locked_left = self.locked_right = False

    def step(
        self,
        torque_left_nm: float,
        torque_right_nm: float,
        speed_left_rad_s: float,
        speed_right_rad_s: float,
        chamber_torque_nm: float,
    ) -> tuple[float, float]:
        """One period of each side's SideLoop; the chamber torque is not used (no shaft)."""
        left, right = self.left, self.right
        u_l = left.step(torque_left_nm, speed_left_rad_s)
        u_r = right.step(torque_right_nm, speed_right_rad_s)
        self.target_speed_left, self.target_speed_right = left.vehicle_speed, right.vehicle_speed
        wheel_l, wheel_r = left.target, right.target
        self.locked_left, self.locked_right = wheel_l.locked, wheel_r.locked
        limit_l = wheel_l.params.adhesion_torque_nm
        limit_r = wheel_r.params.adhesion_torque_nm
        self.transfer_torque_nm = self.turning.update(
            min(-torque_left_nm, limit_l),
            min(-torque_right_nm, limit_r),
            0.5 * (wheel_l.track_speed + wheel_r.track_speed),
        )
        self.radius_m = self.turning.radius_m
        return u_l, u_r


def make_pair(
    axle: AxleLayout,
    vehicle: Vehicle,
    road: Road,
    bench: Bench,
    variant: Variant,
    speed_rad_s: float,
    period_s: float,
    inertia_kgm2: float | None = None,
    shaft: Axle = SHAFT_MODEL,
    delay_periods: int = 1,
) -> Pair:
    """The loop body for the bench's axle: `AxleLoop` (rigid, on `shaft` and the drives' delay
    as configured or identified) or `IndependentPair`."""
    if axle == "rigid":
        return AxleLoop(
            vehicle, road, bench, variant, speed_rad_s, period_s, inertia_kgm2, shaft, delay_periods
        )
    if axle == "independent":
        return IndependentPair(vehicle, road, bench, variant, speed_rad_s, period_s, inertia_kgm2)
    raise ParameterError("axle", f"one of {', '.join(AXLE_LAYOUTS)}", axle)
