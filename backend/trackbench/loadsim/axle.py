"""The two-spindle bench: both sides' plants joined by the hard axle (or turning independently).

The paper's bench (Section 2.1, Fig. 3) joins the left and right spindles by a hard axle with a
torque meter in the test chamber; it plays the vehicle's coupling mechanism. The axle is a stiff
shaft whose twist φ gives the torque the meter reads,

    T_axle = k·φ + c·(ω_L − ω_R),   c = 2·ζ·sqrt(k·J_red),   J_red = J_L·J_R/(J_L + J_R),

positive when the right side holds the left back; it acts as −T_axle on the left spindle and
+T_axle on the right. The torque is taken at the start of the period and the twist integrated
with the new speeds (semi-implicit Euler: stable for ω_n·Ts < 2; the defaults give ω_n·Ts ≈ 0.06).
With `mode="independent"` the sides turn on their own and the meter reads its noise only.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, replace
from typing import Literal

from trackbench.loadsim.plant import Bench, BenchPlant
from trackbench.physics.validation import ParameterError, non_negative, positive

AxleMode = Literal["rigid", "independent"]


@dataclass(frozen=True, slots=True)
class Axle:
    """The hard axle between the two spindles (the paper's bench, Section 2.1 and Fig. 3)."""

    mode: AxleMode = "rigid"
    stiffness_nm_rad: float = 2.0e5  # assumption: a 1 m steel shaft of 60 mm with its couplings
    damping_ratio: float = 0.3  # assumption: couplings and the torque meter's flanges
    meter_noise_nm: float = 5.0  # physics.md §5: 0.1 % of the 5 kN·m torque meter, RMS

    def __post_init__(self) -> None:
        if self.mode not in ("rigid", "independent"):
            raise ParameterError("axle.mode", "'rigid' or 'independent'", self.mode)
        positive("stiffness_nm_rad", self.stiffness_nm_rad)
        non_negative("damping_ratio", self.damping_ratio)
        non_negative("meter_noise_nm", self.meter_noise_nm)


class Shaft:
    """State of the axle: its twist, the torque it carries and the meter's last reading."""

    __slots__ = (
        "_damping",
        "_noise",
        "_ratio",
        "_rng",
        "_stiffness",
        "measured_torque_nm",
        "rigid",
        "torque_nm",
        "twist_rad",
    )

    def __init__(self, axle: Axle, inertia_left_kgm2: float, inertia_right_kgm2: float, seed: int):
        self.rigid = axle.mode == "rigid"
        self._stiffness = axle.stiffness_nm_rad
        self._noise = axle.meter_noise_nm
        self._rng = random.Random(seed)
        self._damping = 0.0
        self.twist_rad = self.torque_nm = self.measured_torque_nm = 0.0
        self._ratio = axle.damping_ratio
        self.retune(inertia_left_kgm2, inertia_right_kgm2)

    def retune(self, inertia_left_kgm2: float, inertia_right_kgm2: float) -> None:
        """c = 2·ζ·sqrt(k·J_red) for the engaged inertias (the couplings' damping ratio holds)."""
        positive("inertia_left_kgm2", inertia_left_kgm2)
        positive("inertia_right_kgm2", inertia_right_kgm2)
        reduced = inertia_left_kgm2 * inertia_right_kgm2 / (inertia_left_kgm2 + inertia_right_kgm2)
        self._damping = 2.0 * self._ratio * math.sqrt(self._stiffness * reduced)

    def sample(self, speed_left_rad_s: float, speed_right_rad_s: float) -> float:
        """T_axle at the start of the period (N·m), and the meter's noisy reading of it."""
        if self.rigid:
            self.torque_nm = self._stiffness * self.twist_rad + self._damping * (
                speed_left_rad_s - speed_right_rad_s
            )
        noise = self._noise
        self.measured_torque_nm = self.torque_nm + (self._rng.gauss(0.0, noise) if noise else 0.0)
        return self.torque_nm

    def advance(self, speed_left_rad_s: float, speed_right_rad_s: float, period_s: float) -> None:
        """φ += (ω_L − ω_R)·Ts with the speeds at the end of the period."""
        if self.rigid:
            self.twist_rad += (speed_left_rad_s - speed_right_rad_s) * period_s


class AxleBench:
    """Both spindles and the axle, one period per `sense` + `step` (as `BenchPlant` for one)."""

    __slots__ = ("_period", "left", "right", "shaft")

    def __init__(self, left: BenchPlant, right: BenchPlant, shaft: Shaft, period_s: float) -> None:
        positive("period_s", period_s)
        self.left, self.right, self.shaft = left, right, shaft
        self._period = period_s

    @property
    def period_s(self) -> float:
        return self._period

    @classmethod
    def at_speed(
        cls,
        bench: Bench,
        axle: Axle,
        inertia_kgm2: tuple[float, float],
        speed_rad_s: float,
        seed: int = 0,
    ) -> AxleBench:
        """Two plants of `bench` (independent sensor noise: seeds 2·seed, 2·seed + 1) at a speed."""
        plants = [
            BenchPlant(reseeded(bench, 2 * seed + i), j, speed_rad_s)
            for i, j in enumerate(inertia_kgm2)
        ]
        return cls(plants[0], plants[1], Shaft(axle, *inertia_kgm2, 2 * seed + 7), bench.period_s)

    def sense(self, torque_left_nm: float, torque_right_nm: float) -> None:
        """Sample the axle (torque at the start of the period) and both sides' sensors."""
        self.shaft.sample(self.left.speed, self.right.speed)
        self.left.sense(torque_left_nm)
        self.right.sense(torque_right_nm)

    def step(
        self,
        command_left_nm: float,
        command_right_nm: float,
        torque_left_nm: float,
        torque_right_nm: float,
    ) -> None:
        """Advance one period under both commands and test torques, the shaft between them.

        J_L·ω̇_L = T_L + M0_L + T_mL − T_axle,   J_R·ω̇_R = T_R + M0_R + T_mR + T_axle.
        """
        axle = self.shaft.torque_nm
        left, right = self.left, self.right
        left.step(command_left_nm, torque_left_nm - axle)
        right.step(command_right_nm, torque_right_nm + axle)
        self.shaft.advance(left.speed, right.speed, self._period)


def reseeded(bench: Bench, seed: int) -> Bench:
    """The same bench with its sensors' noise seeded by `seed` (one seed per side)."""
    return replace(bench, sensors=replace(bench.sensors, seed=seed))
