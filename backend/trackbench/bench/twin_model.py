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

The parameters are the nominal ones plus the twin's truth (bench/truth.py), which the model
applies: flywheels, shaft stiffness and the drive's lag as built; the pads' friction by its
scale, the sliding speed and the disc's fade; the retarder's field as a first-order lag; the
pressure line's dead time before its lag; the torque meters' delay.
"""

from __future__ import annotations

import collections
import dataclasses
from dataclasses import dataclass, field

from trackbench.bench.truth import TwinTruth
from trackbench.loadsim.axle import Axle, AxleBench, AxleMode, Shaft, reseeded
from trackbench.loadsim.plant import Bench, BenchPlant
from trackbench.physics import brakes as brk
from trackbench.physics.brakes import BrakeSystem, Disc

__all__ = ["Axle", "AxleMode", "Commands", "Disc", "TwinModel", "TwinParameters", "inertia_of"]


@dataclass(frozen=True, slots=True)
class TwinParameters:
    """Everything the twin simulates; defaults are the issue-3 bench and the physics brakes."""

    bench: Bench = field(default_factory=Bench)
    brakes: BrakeSystem = field(default_factory=BrakeSystem)  # its disc too
    axle: Axle = field(default_factory=Axle)
    seed: int = 0
    truth: TwinTruth = field(default_factory=TwinTruth.nominal)

    def as_built(self) -> TwinParameters:
        """The static deviations applied: flywheels, the drive's lag, the shaft's stiffness and
        damping."""
        t, bench = self.truth, self.bench
        built = dataclasses.replace(
            bench,
            flywheels_kgm2=tuple(j * t.flywheel_inertia_scale for j in bench.flywheels_kgm2),
            motor=dataclasses.replace(bench.motor, lag_s=t.motor_lag_s),
        )
        axle = dataclasses.replace(
            self.axle,
            stiffness_nm_rad=self.axle.stiffness_nm_rad * t.shaft_stiffness_scale,
            damping_ratio=self.axle.damping_ratio * t.shaft_damping_scale,
        )
        return dataclasses.replace(self, bench=built, axle=axle)


@dataclass(slots=True)
class Commands:
    """What the worker asks of the bench (SI units; torques at the spindle)."""

    motor_torque_nm: list[float] = field(default_factory=lambda: [0.0, 0.0])
    motor_enable: bool = False
    pressure_pa: list[float] = field(default_factory=lambda: [0.0, 0.0])
    retarder_excitation: list[float] = field(default_factory=lambda: [0.0, 0.0])
    flywheels: list[int] = field(default_factory=lambda: [0b111, 0b111])  # bit masks


def _delay_line(delay_s: float, period_s: float) -> collections.deque[float]:
    """A delay of whole periods: push the new value, read the oldest (zeros at first)."""
    periods = round(delay_s / period_s)
    return collections.deque([0.0] * (periods + 1), maxlen=periods + 1)


class _Side:
    """One spindle with its brake, its disc and the truth's delays."""

    __slots__ = ("actuators", "bench", "disc_c", "mechanical_nm", "meter", "plant", "retarder_nm")

    def __init__(self, params: TwinParameters, engaged: int, seed: int) -> None:
        self.bench = reseeded(params.bench, seed)  # independent noise
        self.plant = BenchPlant(self.bench, inertia_of(self.bench, engaged), 0.0)
        truth, dt = params.truth, params.bench.period_s
        self.actuators = brk.BrakeActuators(
            params.brakes.pressure_time_constant_s,
            truth.pressure_dead_time_s,
            truth.retarder_time_constant_s,
            dt,
        )
        self.disc_c = params.brakes.disc.ambient_c
        self.retarder_nm = 0.0
        self.mechanical_nm = 0.0
        self.meter = _delay_line(truth.torque_meter_delay_s, dt)  # torque readings in transit

    @property
    def measured_torque(self) -> float:
        """The torque meter's reading as it leaves the meter (its delay passed)."""
        return self.meter[0]


def inertia_of(bench: Bench, mask: int) -> float:
    """J0 plus the flywheels whose bits are set in `mask` (bit i: flywheel i)."""
    return bench.inertia(tuple(bool(mask >> i & 1) for i in range(len(bench.flywheels_kgm2))))


class TwinModel:
    """Both sides of the bench, one control period per `step()`."""

    def __init__(self, params: TwinParameters | None = None) -> None:
        self.nominal = params or TwinParameters()  # what it was made from: a restart's base
        self.params = params = self.nominal.as_built()
        self.truth = params.truth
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
        cmd, brakes, dt, truth = self.commands, self.params.brakes, self.period_s, self.truth
        if safe_torque_off:
            for side in self.sides:
                side.plant.cut_torque()
        disc = brakes.disc
        left, right = self.sides
        for i, side in enumerate(self.sides):
            speed = side.plant.speed
            pressure, field_ = side.actuators.step(cmd.pressure_pa[i], cmd.retarder_excitation[i])
            side.retarder_nm = brk.retarder_torque(brakes, speed, field_)
            friction = truth.mu_factor(speed, side.disc_c)
            side.mechanical_nm = friction * brk.mechanical_torque(brakes, pressure)
            side.disc_c = disc.step(side.disc_c, side.mechanical_nm, speed, dt)
        brake_left = -(left.retarder_nm + left.mechanical_nm)
        brake_right = -(right.retarder_nm + right.mechanical_nm)
        drive = cmd.motor_enable and not safe_torque_off
        motor = cmd.motor_torque_nm
        self.axle.sense(brake_left, brake_right)
        for side in self.sides:
            side.meter.append(side.plant.measured_torque)
        self.axle.step(
            motor[0] if drive else 0.0, motor[1] if drive else 0.0, brake_left, brake_right
        )
