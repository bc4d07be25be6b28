"""The bench digital twin's physics: two spindles, their brakes, the hard axle. Pure, stepped.

Each side is a `loadsim.plant.BenchPlant` (base inertia and flywheels, spindle friction, loading
motor with lag, delay and limits, speed and torque sensors) braked by the physics library's
brakes: line pressure through its first-order lag to the mechanical brake, the eddy-current
retarder scaled by its excitation command, and a disc with one thermal mass,

    C·dϑ/dt = T_mech·ω − h·(ϑ − ϑ_amb).

The sides are joined by a hard axle: a stiff shaft whose twist φ gives the torque the test
chamber's meter reads, T_axle = k·φ + c·(ω_L − ω_R) (positive when the right side holds the left
back), or they turn independently (a setting). The two plants and the shaft are
`loadsim.axle.AxleBench` (the offline load simulation runs the very same two-spindle plant).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from trackbench.loadsim.axle import Axle, AxleBench, AxleMode, Shaft, reseeded
from trackbench.loadsim.plant import Bench, BenchPlant
from trackbench.physics import brakes as brk
from trackbench.physics.brakes import BrakeSystem
from trackbench.physics.parameters import _non_negative, _positive

__all__ = ["Axle", "AxleMode", "Commands", "Disc", "TwinModel", "TwinParameters", "inertia_of"]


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
        self.bench = reseeded(params.bench, seed)  # independent noise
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
        left, right = (s.plant for s in self.sides)
        shaft = Shaft(params.axle, left.inertia_kgm2, right.inertia_kgm2, params.seed * 2 + 7)
        self.axle = AxleBench(left, right, shaft, self.period_s)

    @property
    def speeds_rad_s(self) -> tuple[float, float]:
        return self.sides[0].plant.speed, self.sides[1].plant.speed

    @property
    def twist_rad(self) -> float:
        return self.axle.shaft.twist_rad

    @property
    def axle_torque_nm(self) -> float:
        """What the shaft carries (N·m), positive when the right side holds the left back."""
        return self.axle.shaft.torque_nm

    @property
    def measured_axle_nm(self) -> float:
        """The chamber torque meter's reading of it (N·m)."""
        return self.axle.shaft.measured_torque_nm

    def engage_flywheels(self, masks: list[int]) -> bool:
        """Engage the flywheel sets (bit masks) — only at standstill, as a clutch would allow."""
        if any(s.plant.speed > 0.0 for s in self.sides):
            return False
        for side, mask in zip(self.sides, masks, strict=True):
            side.plant = BenchPlant(side.bench, inertia_of(side.bench, mask), 0.0)
        axle = self.axle
        axle.left, axle.right = (s.plant for s in self.sides)
        axle.shaft.retune(axle.left.inertia_kgm2, axle.right.inertia_kgm2)
        self.commands.flywheels = list(masks)
        return True

    def step(self, safe_torque_off: bool = False) -> None:
        """Advance one period under `commands`; sensors are sampled at the start of the period.

        Safe torque off cuts the motor torque at once, not through the drive's lag.
        """
        cmd, brakes, dt = self.commands, self.params.brakes, self.period_s
        if safe_torque_off:
            for side in self.sides:
                side.plant.cut_torque()
        disc = self.params.disc
        left, right = self.sides
        for i, side in enumerate(self.sides):
            speed = side.plant.speed
            side.retarder_nm = brk.retarder_torque(brakes, speed, cmd.retarder_excitation[i])
            side.mechanical_nm = brk.mechanical_torque(brakes, side.lag.pressure_pa)
            side.lag.step(cmd.pressure_pa[i], dt)
            heat = side.mechanical_nm * speed - disc.cooling_w_k * (side.disc_c - disc.ambient_c)
            side.disc_c += heat / disc.heat_capacity_j_k * dt
        brake_left = -(left.retarder_nm + left.mechanical_nm)
        brake_right = -(right.retarder_nm + right.mechanical_nm)
        drive = cmd.motor_enable and not safe_torque_off
        motor = cmd.motor_torque_nm
        self.axle.sense(brake_left, brake_right)
        self.axle.step(
            motor[0] if drive else 0.0, motor[1] if drive else 0.0, brake_left, brake_right
        )
