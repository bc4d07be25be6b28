"""The bench digital twin's physics: two spindles, their brakes, the hard axle. Pure, stepped.

Each side is a `loadsim.plant.BenchPlant` (base inertia and flywheels, spindle friction, loading
motor with lag, delay and limits, speed and torque sensors) braked by the physics library's
brakes: line pressure through its first-order lag to the mechanical brake, the eddy-current
retarder scaled by its excitation command, and a disc with one thermal mass,

    C·dϑ/dt = T_mech·ω − h·(ϑ − ϑ_amb).

The sides are joined by a hard axle: a stiff shaft whose twist φ gives the torque the test
chamber's meter reads, T_axle = k·φ + c·(ω_L − ω_R) (positive when the right side holds the left
back), or they turn independently (a setting). The shaft torque is taken at the start of the
period and the twist integrated with the new speeds (semi-implicit: stable for ω_n·Ts < 2).
"""

from __future__ import annotations

import dataclasses
import math
import random
from dataclasses import dataclass, field
from typing import Literal

from trackbench.loadsim.plant import Bench, BenchPlant
from trackbench.physics import brakes as brk
from trackbench.physics.brakes import BrakeSystem
from trackbench.physics.parameters import ParameterError, _non_negative, _positive

AxleMode = Literal["rigid", "independent"]


@dataclass(frozen=True, slots=True)
class Disc:
    """The mechanical brake's disc as one thermal mass."""

    heat_capacity_j_k: float = 6900.0  # assumption: 15 kg of cast iron × 460 J/(kg·K)
    cooling_w_k: float = 25.0  # assumption: convection of a ventilated disc at test speed
    ambient_c: float = 25.0  # assumption: test chamber air

    def __post_init__(self) -> None:
        _positive("heat_capacity_j_k", self.heat_capacity_j_k)
        _non_negative("cooling_w_k", self.cooling_w_k)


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
        _positive("stiffness_nm_rad", self.stiffness_nm_rad)
        _non_negative("damping_ratio", self.damping_ratio)
        _non_negative("meter_noise_nm", self.meter_noise_nm)


@dataclass(frozen=True, slots=True)
class TwinParameters:
    """Everything the twin simulates; defaults are the issue-3 bench and the physics brakes."""

    bench: Bench = field(default_factory=Bench)
    brakes: BrakeSystem = field(default_factory=BrakeSystem)
    disc: Disc = field(default_factory=Disc)
    axle: Axle = field(default_factory=Axle)
    seed: int = 0


@dataclass(slots=True)
class Commands:
    """What the worker asks of the bench (SI units; torques at the spindle)."""

    motor_torque_nm: list[float] = field(default_factory=lambda: [0.0, 0.0])
    motor_enable: bool = False
    pressure_pa: list[float] = field(default_factory=lambda: [0.0, 0.0])
    retarder_excitation: list[float] = field(default_factory=lambda: [0.0, 0.0])
    flywheels: list[int] = field(default_factory=lambda: [0b111, 0b111])  # bit masks


class _Side:
    """One spindle with its brake and disc."""

    __slots__ = ("bench", "disc_c", "lag", "mechanical_nm", "plant", "retarder_nm")

    def __init__(self, params: TwinParameters, engaged: int, seed: int) -> None:
        sensors = dataclasses.replace(params.bench.sensors, seed=seed)  # independent noise
        self.bench = dataclasses.replace(params.bench, sensors=sensors)
        self.plant = BenchPlant(self.bench, inertia_of(self.bench, engaged), 0.0)
        self.lag = brk.PressureLag(params.brakes.pressure_time_constant_s)
        self.disc_c = params.disc.ambient_c
        self.retarder_nm = 0.0
        self.mechanical_nm = 0.0


def inertia_of(bench: Bench, mask: int) -> float:
    """J0 plus the flywheels whose bits are set in `mask` (bit i: flywheel i)."""
    return bench.inertia(tuple(bool(mask >> i & 1) for i in range(len(bench.flywheels_kgm2))))


class TwinModel:
    """Both sides of the bench, one control period per `step()`."""

    def __init__(self, params: TwinParameters | None = None) -> None:
        self.params = params = params or TwinParameters()
        self.commands = Commands()
        self.sides = [
            _Side(params, mask, params.seed * 2 + i)
            for i, mask in enumerate(self.commands.flywheels)
        ]
        self.period_s = params.bench.period_s
        self.twist_rad = 0.0
        self.axle_torque_nm = 0.0
        self.measured_axle_nm = 0.0
        self._rng = random.Random(params.seed * 2 + 7)
        j_red = 1.0 / sum(1.0 / s.plant.inertia_kgm2 for s in self.sides)
        axle = params.axle
        self._damping = 2.0 * axle.damping_ratio * math.sqrt(axle.stiffness_nm_rad * j_red)

    @property
    def speeds_rad_s(self) -> tuple[float, float]:
        return self.sides[0].plant.speed, self.sides[1].plant.speed

    def engage_flywheels(self, masks: list[int]) -> bool:
        """Engage the flywheel sets (bit masks) — only at standstill, as a clutch would allow."""
        if any(s.plant.speed > 0.0 for s in self.sides):
            return False
        for side, mask in zip(self.sides, masks, strict=True):
            side.plant = BenchPlant(side.bench, inertia_of(side.bench, mask), 0.0)
        self.commands.flywheels = list(masks)
        return True

    def step(self, safe_torque_off: bool = False) -> None:
        """Advance one period under `commands`; sensors are sampled at the start of the period."""
        cmd, brakes, dt = self.commands, self.params.brakes, self.period_s
        rigid = self.params.axle.mode == "rigid"
        if rigid:
            w_l, w_r = self.speeds_rad_s
            self.axle_torque_nm = (
                self.params.axle.stiffness_nm_rad * self.twist_rad + self._damping * (w_l - w_r)
            )
        else:
            self.axle_torque_nm = 0.0
        noise = self.params.axle.meter_noise_nm
        self.measured_axle_nm = self.axle_torque_nm + (
            self._rng.gauss(0.0, noise) if noise else 0.0
        )
        drive = cmd.motor_enable and not safe_torque_off
        for i, side in enumerate(self.sides):
            plant = side.plant
            speed = plant.speed
            side.retarder_nm = brk.retarder_torque(brakes, speed, cmd.retarder_excitation[i])
            side.mechanical_nm = brk.mechanical_torque(brakes, side.lag.pressure_pa)
            brake = side.retarder_nm + side.mechanical_nm
            plant.sense(-brake)
            axle = -self.axle_torque_nm if i == 0 else self.axle_torque_nm
            plant.step(cmd.motor_torque_nm[i] if drive else 0.0, -brake + axle)
            side.lag.step(cmd.pressure_pa[i], dt)
            disc = self.params.disc
            heat = side.mechanical_nm * speed - disc.cooling_w_k * (side.disc_c - disc.ambient_c)
            side.disc_c += heat / disc.heat_capacity_j_k * dt
        if rigid:
            w_l, w_r = self.speeds_rad_s
            self.twist_rad += (w_l - w_r) * dt
