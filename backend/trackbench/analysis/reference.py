"""The reference for E: what the real vehicle does with the same brakes (issue 4, item 7).

The nominal brake models — the line pressure through the valve's dead time and the line's lag to
the mechanical brake, its pads fading with the disc's temperature (the disc starting as hot as
the bench's was at the stop's start), the eddy-current retarder's field lag at the vehicle's own
speed — receive the very brake commands the run gave the bench (its recorded pressure and
retarder commands, the blending decided once, by the loop) and act on the true vehicle: the
vehicle model the worker's load simulation follows (the coupled pair for a hard-axle bench, two
independent wheels otherwise) with its full inertia, and no bench and no loading motor. So E
measures what the load simulation fails to reproduce, and where the bench's brakes differ from
their nominal model, that too (stops.py tells which). The series are then "measured" by sensors
with the bench's noise and resolution, so that both sides of E are measured signals (physics.md
§5). After the bench's stop the last commands are held until the reference vehicle stops too.
`simulated_reference` / `reference_of` build it from a recorded stop's rows: its brake commands
and its discs' temperatures at the brake's start.
"""

from __future__ import annotations

import csv
import random
from dataclasses import dataclass

import numpy as np

from trackbench.arrays import Array
from trackbench.contracts.channels import COLUMN
from trackbench.contracts.plans import STANDSTILL_RPM, Step, StopWindow
from trackbench.loadsim.coupled_vehicle import CoupledVehicle, Turning
from trackbench.loadsim.target import VehicleWheel, WheelTarget
from trackbench.physics import brakes as brk
from trackbench.physics.brakes import PA_PER_MPA, RPM_PER_RAD_S
from trackbench.physics.parameters import Road
from trackbench.worker.settings import LoopSettings

MAX_STOP_S = 120.0


@dataclass(frozen=True)
class ReferenceStop:
    """Measured-like reference series of one stop, from brake start, one sample per period."""

    road: Road
    pressure_mpa: float
    speed_rpm_left: Array
    speed_rpm_right: Array
    brake_torque_nm_left: Array
    brake_torque_nm_right: Array
    transfer_torque_nm: Array


class _IndependentWheels:
    """Two wheels that lock on their own; T_d from their ground torques (reported only)."""

    def __init__(self, settings: LoopSettings, road: Road, speed: float) -> None:
        v, dt = settings.vehicle, settings.period_s
        self.wheels = [VehicleWheel(WheelTarget.of(v, road, side), speed, dt) for side in (1, 2)]
        self.turning = Turning(v, road)

    def step(self, torque_left: float, torque_right: float) -> None:
        ground = [
            w.params.adhesion_torque_nm if w.locked else -t
            for w, t in zip(self.wheels, (torque_left, torque_right), strict=True)
        ]
        self.turning.update(
            ground[0], ground[1], 0.5 * (self.wheels[0].speed + self.wheels[1].speed)
        )
        self.wheels[0].step(torque_left)
        self.wheels[1].step(torque_right)

    @property
    def speeds(self) -> tuple[float, float]:
        return self.wheels[0].speed, self.wheels[1].speed

    @property
    def transfer_torque_nm(self) -> float:
        return self.turning.transfer_torque_nm


class _Coupled:
    def __init__(self, settings: LoopSettings, road: Road, speed: float) -> None:
        self.vehicle = CoupledVehicle(settings.vehicle, road, speed, settings.period_s)

    def step(self, torque_left: float, torque_right: float) -> None:
        self.vehicle.step(torque_left, torque_right)

    @property
    def speeds(self) -> tuple[float, float]:
        return self.vehicle.speed, self.vehicle.speed

    @property
    def transfer_torque_nm(self) -> float:
        return self.vehicle.transfer_torque_nm


def _measured(values: list[float], noise: float, resolution: float, rng: random.Random) -> Array:
    x = (
        np.asarray(values) + np.asarray([rng.gauss(0.0, noise) for _ in values])
        if noise
        else np.asarray(values)
    )
    return np.round(x / resolution) * resolution if resolution else x


def reference_stop(
    settings: LoopSettings,
    road: Road,
    pressure_mpa: float,
    initial_speed_rpm: float,
    commands: Array,
    disc_c: tuple[float, float] | None = None,
    seed: int = 1,
) -> ReferenceStop:
    """The stop from `initial_speed_rpm` under `commands`, rows of per-period
    (pressure_left_mpa, pressure_right_mpa, retarder_left_pct, retarder_right_pct); the discs
    start at `disc_c` (°C; default the ambient)."""
    dt = settings.period_s
    speed = initial_speed_rpm / RPM_PER_RAD_S
    vehicle = (_Coupled if settings.axle == "rigid" else _IndependentWheels)(settings, road, speed)
    sides = [brk.SideBrakes(settings.brakes, dt, disc_c[i] if disc_c else None) for i in range(2)]
    rows: list[tuple[float, float, float, float, float]] = []
    last = len(commands) - 1
    for k in range(round(MAX_STOP_S / dt)):
        command = commands[min(k, last)]
        speeds = vehicle.speeds
        torques = []
        for i, (side, w) in enumerate(zip(sides, speeds, strict=True)):
            _, retarder, mechanical = side.step(command[i] * PA_PER_MPA, command[2 + i] / 100.0, w)
            torques.append(retarder + mechanical)
        vehicle.step(-torques[0], -torques[1])
        rows.append((speeds[0], speeds[1], torques[0], torques[1], vehicle.transfer_torque_nm))
        if k >= last and max(speeds) * RPM_PER_RAD_S < STANDSTILL_RPM:
            break
    sensors = settings.bench.sensors
    rng = random.Random(seed)
    cols = list(zip(*rows, strict=True))
    speed_noise, speed_lsb = (
        sensors.speed_noise_rad_s * RPM_PER_RAD_S,
        sensors.speed_resolution_rad_s * RPM_PER_RAD_S,
    )
    torque_args = (sensors.torque_noise_nm, sensors.torque_resolution_nm)
    return ReferenceStop(
        road=road,
        pressure_mpa=pressure_mpa,
        speed_rpm_left=_measured([w * RPM_PER_RAD_S for w in cols[0]], speed_noise, speed_lsb, rng),
        speed_rpm_right=_measured(
            [w * RPM_PER_RAD_S for w in cols[1]], speed_noise, speed_lsb, rng
        ),
        brake_torque_nm_left=_measured(list(cols[2]), *torque_args, rng),
        brake_torque_nm_right=_measured(list(cols[3]), *torque_args, rng),
        transfer_torque_nm=_measured(list(cols[4]), sensors.torque_noise_nm, 0.0, rng),
    )


BRAKE_COMMANDS = (  # the recorded brake commands that drive the reference
    "pressure_cmd_mpa_left",
    "pressure_cmd_mpa_right",
    "retarder_cmd_pct_left",
    "retarder_cmd_pct_right",
)


def brake_commands(rows: np.ndarray) -> np.ndarray:
    """The recorded brake commands of `rows`, columns in BRAKE_COMMANDS order."""
    return rows[:, [COLUMN[name] for name in BRAKE_COMMANDS]]


def simulated_reference(
    data: np.ndarray, window: StopWindow, settings: LoopSettings
) -> ReferenceStop:
    """The reference of one recorded stop: the true vehicle driven by the stop's own commands."""
    rows = data[window.first_sample : window.last_sample]
    return reference_of(rows, window.step, window.initial_speed_rpm, settings)


def reference_of(
    rows: np.ndarray, step: Step, initial_speed_rpm: float, settings: LoopSettings
) -> ReferenceStop:
    """The reference of a stop's recorded `rows` (its first the brake's start), from
    `initial_speed_rpm`, its discs as hot as the bench's were."""
    return reference_stop(
        settings,
        step.road,
        step.pressure_mpa,
        initial_speed_rpm,
        brake_commands(rows),
        disc_temperatures(rows[0]),
    )


def disc_temperatures(row: np.ndarray) -> tuple[float, float]:
    """The discs' temperatures (°C) in a recorded row: where a stop's reference starts."""
    return float(row[COLUMN["disc_temp_c_left"]]), float(row[COLUMN["disc_temp_c_right"]])


#: Columns of an imported vehicle measurement: one row per sample, `stop` numbers the plan's
#: stops from 1, `t_s` runs from that stop's brake start; `transfer_torque_nm` is optional.
MEASURED_COLUMNS = (
    "stop",
    "t_s",
    "speed_rpm_left",
    "speed_rpm_right",
    "brake_torque_nm_left",
    "brake_torque_nm_right",
)


class MeasurementError(ValueError):
    """An imported measurement that cannot serve as a reference; says which row or column."""


def load_measurement(
    path: str, road_of: dict[int, tuple[Road, float]], period_s: float
) -> dict[int, ReferenceStop]:
    """Vehicle measurements from a CSV file, resampled onto the loop's period, per stop number.

    `road_of` gives each stop number its road and pressure (from the plan). Alignment in time
    to the bench's series happens in `stops.compare_stop`, as for the simulated reference.
    """
    try:
        with open(path, encoding="utf-8", newline="") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as exc:
        raise MeasurementError(f"cannot read {path!r}: {exc.strerror}") from None
    if not rows:
        raise MeasurementError(f"{path}: no rows")
    missing = [c for c in MEASURED_COLUMNS if c not in rows[0]]
    if missing:
        raise MeasurementError(
            f"{path}: expected the columns {', '.join(MEASURED_COLUMNS)}; "
            f"missing {', '.join(missing)}"
        )
    columns = [
        *MEASURED_COLUMNS,
        *(["transfer_torque_nm"] if "transfer_torque_nm" in rows[0] else []),
    ]
    by_stop: dict[int, list[list[float]]] = {}
    for line, row in enumerate(rows, start=2):
        try:
            values = [float(row[c]) for c in columns]
        except (TypeError, ValueError):
            raise MeasurementError(
                f"{path}, line {line}: expected numbers in {', '.join(columns)}"
            ) from None
        by_stop.setdefault(int(values[0]), []).append(values[1:])
    out: dict[int, ReferenceStop] = {}
    for stop, samples in by_stop.items():
        if stop not in road_of:
            raise MeasurementError(
                f"{path}: stop {stop} is not a stop of the plan (1–{len(road_of)})"
            )
        data = np.asarray(samples)
        t = data[:, 0]
        if np.any(np.diff(t) <= 0):
            raise MeasurementError(f"{path}: stop {stop}: t_s must increase")
        grid = np.arange(0.0, t[-1], period_s)
        series = [np.interp(grid, t, data[:, k]) for k in range(1, data.shape[1])]
        if len(series) == 4:
            series.append(np.zeros_like(grid))  # no T_d measured: that channel reads as absent
        road, pressure = road_of[stop]
        out[stop] = ReferenceStop(road, pressure, *series)
    return out
