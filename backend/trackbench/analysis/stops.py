"""The Table 3 of a run: E_max per channel per stop, against the limits and the paper's figures.

Each brake step of a run is one stop. Its bench series (the recorded measurements) are compared
with the reference — what the real vehicle does with the same brakes (reference.py) — channel by
channel with `error.relative_error` (physics.md §5): left brake torque, right brake torque, wheel
speed (the worse of the two spindles) and the chamber torque against the model's T_d. A channel
whose reference never leaves the sensor noise (T_d of a stop that locks nothing) has no E.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from trackbench.analysis.error import relative_error
from trackbench.analysis.reference import ReferenceStop, reference_stop
from trackbench.worker.loop import LoopSettings, StopWindow
from trackbench.worker.recorder import COLUMN

ACCEPTANCE_LIMIT = 0.05  # physics.md §5: E_max < 5 % per channel
CHANNELS = ("left_torque", "right_torque", "speed", "chamber_torque")
#: physics.md §5, Table 3 of the paper: E_max its bench reached (left, right torque, speed)
TABLE3 = {
    "horizontal": {"left_torque": 0.017, "right_torque": 0.016, "speed": 0.009},
    "longitudinal": {"left_torque": 0.023, "right_torque": 0.032, "speed": 0.029},
    "lateral": {"left_torque": 0.035, "right_torque": 0.027, "speed": 0.035},
}
#: Below these peaks a reference is sensor noise, and E would divide noise by noise.
MEANINGFUL_PEAK = {"torque": 50.0, "speed": 10.0}  # N·m (10× the meter's noise), rpm


MAX_LAG_SAMPLES = 20  # the bench's measurements trail its commands by a few periods at most
VERDICT_CHANNELS = ("left_torque", "right_torque", "speed")  # the paper's Table 3
BRAKE_COMMANDS = (  # the recorded brake commands that drive the reference
    "pressure_cmd_mpa_left",
    "pressure_cmd_mpa_right",
    "retarder_cmd_pct_left",
    "retarder_cmd_pct_right",
)


def command_lag(bench: np.ndarray, reference: np.ndarray, max_lag: int = MAX_LAG_SAMPLES) -> float:
    """Samples (fractional) by which `bench` trails `reference`: the best match of their edges.

    The bench measures a command one or more periods after the loop gave it (link and sensor
    latency, and over CAN the phase between the worker's and the bench's periods); the reference
    has none. The cross-correlation of the two series' differences peaks at the lag; a parabola
    through the peak and its neighbours gives the fraction of a sample. Aligning on the brake
    torque's edges puts both on one time axis before E is taken ("aligned in time", §5).
    """
    n = min(len(bench), len(reference))
    db, dr = np.diff(bench[:n]), np.diff(reference[:n])
    scores = [float(np.dot(db[lag:], dr[: len(dr) - lag])) for lag in range(max_lag + 1)]
    k = int(np.argmax(scores))
    if 0 < k < max_lag:
        left, peak, right = scores[k - 1], scores[k], scores[k + 1]
        curvature = left - 2.0 * peak + right
        if curvature < 0.0:
            return k + 0.5 * (left - right) / curvature
    return float(k)


def shifted(x: np.ndarray, lag: float) -> np.ndarray:
    """x read `lag` samples later (linear interpolation): x_shifted[i] = x(i + lag)."""
    positions = np.arange(len(x) - math.ceil(lag), dtype=np.float64) + lag
    return np.asarray(np.interp(positions, np.arange(len(x), dtype=np.float64), x))


@dataclass(frozen=True)
class ChannelError:
    e_max: float | None
    masked: int
    removed: int
    note: str = ""
    rms: float | None = None  # RMS of bench − reference over the compared samples, channel unit


@dataclass(frozen=True)
class StopResult:
    """One row group of the Table 3 style table."""

    road: str
    pressure_mpa: float
    channels: dict[str, ChannelError]
    limit: float = ACCEPTANCE_LIMIT

    @property
    def e_max(self) -> dict[str, float | None]:
        return {name: ch.e_max for name, ch in self.channels.items()}

    @property
    def rms_error(self) -> dict[str, float | None]:
        """Per channel, in its unit (N·m, rpm): where a reference is small, E says less."""
        return {name: ch.rms for name, ch in self.channels.items()}

    @property
    def verdict(self) -> str:
        """pass when each Table 3 channel has an E below the limit (chamber torque is reported)."""
        values = [self.channels[name].e_max for name in VERDICT_CHANNELS]
        return "pass" if all(e is not None and e < self.limit for e in values) else "fail"

    def as_json(self) -> dict[str, Any]:
        """The stop's row of the Table 3 style table, the paper's figures beside it."""
        return {
            "road": self.road,
            "pressure_mpa": self.pressure_mpa,
            "e_max": self.e_max,
            "rms_error": self.rms_error,
            "verdict": self.verdict,
            "limit": self.limit,
            "table3": TABLE3.get(self.road),
            "notes": {k: c.note for k, c in self.channels.items() if c.note},
        }


def _channel(bench: np.ndarray, reference: np.ndarray, rate_hz: float, kind: str) -> ChannelError:
    n = min(len(bench), len(reference))
    if n < 64:
        return ChannelError(None, 0, 0, "stop too short to compare")
    bench, reference = bench[:n], reference[:n]
    if np.max(np.abs(reference)) < MEANINGFUL_PEAK[kind]:
        return ChannelError(None, n, 0, "reference within sensor noise throughout")
    err = relative_error(bench, reference, rate_hz)
    e_max = None if math.isnan(err.e_max) else err.e_max
    rms = None if math.isnan(err.rms_error) else err.rms_error
    return ChannelError(e_max, err.masked, err.removed, rms=rms)


def compare_stop(
    data: np.ndarray,
    first: int,
    last: int,
    reference: ReferenceStop,
    period_s: float,
    axle: str = "rigid",
) -> StopResult:
    """E of one stop: bench samples [first, last) against the reference, aligned at brake start."""
    rows = data[first:last]
    rate = 1.0 / period_s
    lag = command_lag(
        rows[:, COLUMN["brake_torque_nm_left"]] + rows[:, COLUMN["brake_torque_nm_right"]],
        reference.brake_torque_nm_left + reference.brake_torque_nm_right,
    )

    def col(name: str) -> np.ndarray:
        return shifted(rows[:, COLUMN[name]], lag)

    speed = [
        _channel(col(f"speed_rpm_{side}"), getattr(reference, f"speed_rpm_{side}"), rate, "speed")
        for side in ("left", "right")
    ]
    worst_speed = max(speed, key=lambda ch: -1.0 if ch.e_max is None else ch.e_max)
    channels = {
        "left_torque": _channel(
            col("brake_torque_nm_left"), reference.brake_torque_nm_left, rate, "torque"
        ),
        "right_torque": _channel(
            col("brake_torque_nm_right"), reference.brake_torque_nm_right, rate, "torque"
        ),
        "speed": worst_speed,
        "chamber_torque": _channel(
            col("chamber_torque_nm"), reference.transfer_torque_nm, rate, "torque"
        )
        if axle == "rigid"
        else ChannelError(None, 0, 0, "independent sides: no axle carries T_d"),
    }
    return StopResult(reference.road.kind, reference.pressure_mpa, channels)


def analyse_run(
    data: np.ndarray,
    stops: list[StopWindow],
    settings: LoopSettings,
    measured: dict[int, ReferenceStop] | None = None,
) -> list[StopResult]:
    """E per channel for every stop that ran to its end, against the simulated reference, or
    against an imported vehicle measurement where `measured` has that stop (numbered from 1)."""
    results = []
    for number, window in enumerate(stops, start=1):
        if window.last_sample <= window.first_sample:
            continue
        if measured and number in measured:
            results.append(
                compare_stop(
                    data,
                    window.first_sample,
                    window.last_sample,
                    measured[number],
                    settings.period_s,
                    settings.axle,
                )
            )
            continue
        rows = data[window.first_sample : window.last_sample]
        commands = rows[:, [COLUMN[name] for name in BRAKE_COMMANDS]]
        reference = reference_stop(
            settings, window.step.road, window.step.pressure_mpa, window.initial_speed_rpm, commands
        )
        results.append(
            compare_stop(
                data,
                window.first_sample,
                window.last_sample,
                reference,
                settings.period_s,
                settings.axle,
            )
        )
    return results
