"""Offline runs: input → bench plant ⇄ loop body, recorded, with their summaries.

The loop is the real-time one: per period the input's torque acts on the plant, the sensors
sample, the loop body commands the motor, the plant advances. The bench as built differs from
the model the controllers know (`inertia_deviation`, `friction_factor`), as a real one does.

- `layout="single"`: one side, `SideLoop` on one `BenchPlant` (`simulate`).
- `layout="axle"`: the stop on the two-spindle hard-axle bench, `AxleLoop` on an `AxleBench`
  (both sides braked at the same pressure; `simulate_axle`).

Their summaries (E, the inertia fit) are analysis/offline.py's.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal, NamedTuple

import numpy as np

from trackbench.arrays import Array, BoolArray
from trackbench.loadsim.axle import Axle, AxleBench
from trackbench.loadsim.axle_loop import AxleLoop
from trackbench.loadsim.controllers import Variant, make_controller
from trackbench.loadsim.coupled_vehicle import CoupledVehicle
from trackbench.loadsim.inertia import FlywheelChoice, select_flywheels
from trackbench.loadsim.loop import SideLoop
from trackbench.loadsim.plant import Bench, BenchPlant
from trackbench.loadsim.scenarios import SPECS, InputName, TestTorque, make_input
from trackbench.loadsim.target import VehicleWheel, WheelTarget
from trackbench.loadsim.tuning import design
from trackbench.physics import TABLE2_ROADS, BrakeSystem, ParameterError, Road, Vehicle
from trackbench.physics.validation import finite

FlywheelMode = Literal["auto", "none"]
BenchLayout = Literal["single", "axle"]
LAYOUTS: tuple[BenchLayout, ...] = ("axle", "single")
SETTLE_AFTER_STOP_S = 0.2  # the stop's record ends this long after both are at rest
# assumption: the flywheel choice needs the stop's torque envelope, not its 1 ms detail
PREDICTION_PERIOD_S = 0.01


@dataclass(frozen=True, slots=True)
class RunConfig:
    """One offline run; defaults are the issue's: 1 kHz, motor lag 2 ms, sensor noise on."""

    input: InputName = "stop"
    variant: Variant = "d"
    pressure_mpa: float = 1.0  # Section 5.3: 1, 2 or 3 MPa (the stop only)
    side: int = 1  # 1: low-adhesion side (Table 2 φ1), 2: high
    vehicle: Vehicle = field(default_factory=Vehicle)
    road: Road = field(default_factory=lambda: TABLE2_ROADS["horizontal"])
    brakes: BrakeSystem = field(default_factory=BrakeSystem)
    bench: Bench = field(default_factory=Bench)  # the model the controllers are designed on
    # assumption: the as-built bench differs from its model — inertia known to 1 % (a run-down
    # test), friction 20 % above the model (it drifts with temperature and seal wear).
    inertia_deviation: float = 0.01
    friction_factor: float = 1.2
    flywheels: FlywheelMode = "auto"  # "auto": select_flywheels; "none": the base inertia only
    duration_s: float | None = None  # None: the input's own (SPECS)
    # "single": one side (`side`) on one spindle; "axle": both sides on the hard-axle bench
    # (the paper's bench, Section 2.1), the stop only
    layout: BenchLayout = "single"
    axle: Axle = field(default_factory=Axle)  # the as-built shaft of the axle layout

    def __post_init__(self) -> None:
        if self.input not in SPECS:
            raise ParameterError("input", "ramp, square or stop", self.input)
        if self.flywheels not in ("auto", "none"):
            raise ParameterError("flywheels", "auto or none", self.flywheels)
        if not (finite(self.inertia_deviation) and abs(self.inertia_deviation) < 0.5):
            raise ParameterError(
                "inertia_deviation", "a fraction in (−0.5, 0.5)", self.inertia_deviation
            )
        if self.duration_s is not None and not (finite(self.duration_s) and self.duration_s > 0):
            raise ParameterError("duration_s", "a positive duration", self.duration_s)
        if self.layout not in LAYOUTS:
            raise ParameterError("layout", "axle or single", self.layout)
        if self.layout == "axle" and (self.input != "stop" or self.axle.mode != "rigid"):
            raise ParameterError(
                "layout",
                "the stop on a rigid axle (ramp and square are one-side inputs)",
                self.input,
            )


@dataclass(frozen=True, slots=True)
class LoadSimRun:
    """Recorded series (one row per period) and what was chosen."""

    config: RunConfig
    target: WheelTarget
    choice: FlywheelChoice
    t_s: Array
    brake_torque_nm: Array  # the test torque as measured
    omega_vehicle_rad_s: Array  # ω_em of the target
    omega_bench_rad_s: Array  # the spindle speed as measured
    motor_torque_nm: Array  # the motor's torque acting on the spindle
    locked: BoolArray  # the target's wheel is locked


def predict(config: RunConfig, target: WheelTarget) -> tuple[Array, Array, Array]:
    """The vehicle's own run of the input (an ideal bench): series of T, R and M0 (N·m)."""
    spec = SPECS[config.input]
    h = max(PREDICTION_PERIOD_S, config.bench.period_s)
    source = make_input(config.input, config.brakes, config.pressure_mpa, h)
    wheel = VehicleWheel(target, spec.initial_speed_rad_s, h)
    n = round((config.duration_s or spec.duration_s) / h)
    rows = np.empty((n, 3))
    friction = config.bench.friction.torque
    for k in range(n):
        w = wheel.speed
        torque = source.torque(k * h, w)
        rows[k] = (torque, target.resistance(w), friction(w))
        wheel.step(torque)
    return rows[:, 0], rows[:, 1], rows[:, 2]


def choose_flywheels(config: RunConfig, target: WheelTarget) -> FlywheelChoice:
    """`select_flywheels` on the predicted run, or the base inertia alone."""
    if config.flywheels == "none":
        none = (False,) * len(config.bench.flywheels_kgm2)
        j = config.bench.inertia(none)
        return FlywheelChoice(none, j, float("nan"), (), True, "no flywheels asked for")
    return select_flywheels(config.bench, target.inertia_kgm2, *predict(config, target))


class Rig(NamedTuple):
    """One side assembled: the loop body, the as-built plant it drives and the test input."""

    loop: SideLoop
    plant: BenchPlant
    source: TestTorque
    target: WheelTarget
    choice: FlywheelChoice


def build(config: RunConfig) -> Rig:
    """Target, flywheel choice, controller, as-built plant and input of one side, at rest."""
    spec = SPECS[config.input]
    h = config.bench.period_s
    target = WheelTarget.of(config.vehicle, config.road, config.side)
    choice = choose_flywheels(config, target)
    built = replace(config.bench, friction=config.bench.friction.scaled(config.friction_factor))
    plant = BenchPlant(
        built, choice.inertia_kgm2 * (1.0 + config.inertia_deviation), spec.initial_speed_rad_s
    )
    wheel = VehicleWheel(target, spec.initial_speed_rad_s, h)
    controller = make_controller(
        config.variant, design(config.bench, choice.inertia_kgm2), spec.initial_speed_rad_s
    )
    source = make_input(config.input, config.brakes, config.pressure_mpa, h)
    return Rig(SideLoop(wheel, controller), plant, source, target, choice)


def simulate(config: RunConfig) -> LoadSimRun:
    """Run the closed loop over the input; the stop ends 0.2 s after bench and vehicle rest."""
    spec = SPECS[config.input]
    h = config.bench.period_s
    loop, plant, source, target, choice = build(config)
    wheel = loop.target
    n = round((config.duration_s or spec.duration_s) / h)
    cols: list[list[float]] = [[0.0] * n for _ in range(5)]
    t_col, torque_col, vehicle_col, bench_col, motor_col = cols
    locked = [False] * n
    ends_on_rest = config.input == "stop" and config.duration_s is None
    end = n
    # Bound methods as locals: this loop is the offline speed figure of `make bench`.
    torque_of, sense, loop_step, plant_step = source.torque, plant.sense, loop.step, plant.step
    for k in range(n):
        if k == end:
            break
        t = k * h
        torque = torque_of(t, plant.speed)
        sense(torque)
        measured = plant.measured_torque
        t_col[k], torque_col[k], bench_col[k] = t, measured, plant.measured_speed
        motor_col[k], locked[k] = plant.motor_torque, wheel.locked
        plant_step(loop_step(measured, plant.measured_speed), torque)
        vehicle_col[k] = loop.vehicle_speed
        if ends_on_rest and end == n and plant.speed == 0.0 and wheel.speed == 0.0:
            end = min(n, k + round(SETTLE_AFTER_STOP_S / h))
    end = min(end, n)
    return LoadSimRun(
        config=config,
        target=target,
        choice=choice,
        t_s=np.array(t_col[:end]),
        brake_torque_nm=np.array(torque_col[:end]),
        omega_vehicle_rad_s=np.array(vehicle_col[:end]),
        omega_bench_rad_s=np.array(bench_col[:end]),
        motor_torque_nm=np.array(motor_col[:end]),
        locked=np.array(locked[:end], dtype=bool),
    )


@dataclass(frozen=True, slots=True)
class AxleRun:
    """Recorded series of a hard-axle stop (one row per period) and what was chosen."""

    config: RunConfig
    target: CoupledVehicle  # at the end of the run (its parameters: .left, .right)
    choice: FlywheelChoice  # the same set on both sides
    t_s: Array
    torque_left_nm: Array  # the brake torques as measured
    torque_right_nm: Array
    omega_vehicle_rad_s: Array  # ω_em of the coupled target
    omega_bench_rad_s: Array  # the mean spindle speed as measured
    motor_left_nm: Array  # the motors' torques acting on the spindles
    motor_right_nm: Array
    chamber_torque_nm: Array  # the shaft torque as the chamber's meter reads it
    transfer_torque_nm: Array  # the model's T_d/i_r
    saturated_left: BoolArray  # the side's brake at or beyond its adhesion limit
    saturated_right: BoolArray
    pair_locked: BoolArray


def predict_pair(config: RunConfig) -> tuple[Array, Array, Array]:
    """The coupled vehicle's own stop: per side T + shaft torque, the rest R', and M0 (N·m).

    For side i the spindle must give dω/dt = a of the vehicle under its brake T_i and the shaft's
    torque S_i (−T_d/i_r on the left, +T_d/i_r on the right). With T'_i = T_i + S_i and
    R'_i = J_em·a − T'_i, `mixed_inertia_torque` gives that side's motor torque; both sides'
    series are returned one after the other, so `select_flywheels` minimises the larger peak.
    """
    spec = SPECS[config.input]
    h = max(PREDICTION_PERIOD_S, config.bench.period_s)
    sources = [make_input(config.input, config.brakes, config.pressure_mpa, h) for _ in range(2)]
    vehicle = CoupledVehicle(config.vehicle, config.road, spec.initial_speed_rad_s, h)
    j_em = vehicle.left.inertia_kgm2
    n = round((config.duration_s or spec.duration_s) / h)
    rows = np.empty((2, n, 3))
    friction = config.bench.friction.torque
    for k in range(n):
        w = vehicle.speed
        t_l, t_r = (source.torque(k * h, w) for source in sources)
        a = vehicle.step(t_l, t_r)
        shaft = vehicle.transfer_torque_nm
        for i, torque in enumerate((t_l - shaft, t_r + shaft)):
            rows[i, k] = (torque, j_em * a - torque, friction(w))
    both = rows.reshape(2 * n, 3)
    return both[:, 0], both[:, 1], both[:, 2]


def simulate_axle(config: RunConfig) -> AxleRun:
    """The stop on the hard-axle bench; it ends 0.2 s after both spindles and the vehicle rest."""
    if config.layout != "axle":
        raise ParameterError("layout", "axle", config.layout)
    spec = SPECS[config.input]
    h, w0 = config.bench.period_s, spec.initial_speed_rad_s
    j_em = config.vehicle.spindle_equivalent_inertia
    if config.flywheels == "none":
        choice = choose_flywheels(config, WheelTarget.of(config.vehicle, config.road, 1))
    else:
        choice = select_flywheels(config.bench, j_em, *predict_pair(config))
    j = choice.inertia_kgm2
    built = replace(config.bench, friction=config.bench.friction.scaled(config.friction_factor))
    j_built = j * (1.0 + config.inertia_deviation)
    rig = AxleBench.at_speed(built, config.axle, (j_built, j_built), w0)
    loop = AxleLoop(config.vehicle, config.road, config.bench, config.variant, w0, h, j)
    sources = [make_input(config.input, config.brakes, config.pressure_mpa, h) for _ in range(2)]
    n = round((config.duration_s or spec.duration_s) / h)
    cols: list[list[float]] = [[0.0] * n for _ in range(9)]
    t_col, tl_col, tr_col, veh_col, bench_col, ml_col, mr_col, ch_col, td_col = cols
    flags: list[list[bool]] = [[False] * n for _ in range(3)]
    sat_l, sat_r, locked = flags
    left, right, shaft, coupled = rig.left, rig.right, rig.shaft, loop.target
    ends_on_rest = config.duration_s is None
    end = n
    for k in range(n):
        if k == end:
            break
        t = k * h
        torque_l = sources[0].torque(t, left.speed)
        torque_r = sources[1].torque(t, right.speed)
        rig.sense(torque_l, torque_r)
        m_l, m_r = left.measured_torque, right.measured_torque
        t_col[k], tl_col[k], tr_col[k] = t, m_l, m_r
        bench_col[k] = 0.5 * (left.measured_speed + right.measured_speed)
        ml_col[k], mr_col[k], ch_col[k] = (
            left.motor_torque,
            right.motor_torque,
            shaft.measured_torque_nm,
        )
        u_l, u_r = loop.step(m_l, m_r, left.measured_speed, right.measured_speed, ch_col[k])
        veh_col[k], td_col[k] = loop.target_speed_left, loop.transfer_torque_nm
        sat_l[k], sat_r[k], locked[k] = loop.locked_left, loop.locked_right, coupled.pair_locked
        rig.step(u_l, u_r, torque_l, torque_r)
        resting = left.speed == 0.0 and right.speed == 0.0 and coupled.speed == 0.0
        if ends_on_rest and end == n and resting:
            end = min(n, k + round(SETTLE_AFTER_STOP_S / h))
    end = min(end, n)
    series = [np.array(c[:end]) for c in cols]
    masks = [np.array(f[:end], dtype=bool) for f in flags]
    return AxleRun(config, coupled, choice, *series, *masks)
