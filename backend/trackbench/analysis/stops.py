"""The Table 3 of a run: E_max per channel per stop, against the limits and the paper's figures.

Each brake step of a run is one stop. Its bench series (the recorded measurements) are compared
with the reference — what the real vehicle does with the same brakes (reference.py) — channel by
channel with `error.relative_error` (physics.md §5): left brake torque, right brake torque, wheel
speed (the worse of the two spindles) and the chamber torque against the model's T_d. A channel
whose reference never leaves the sensor noise (T_d of a stop that locks nothing) has no E.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from trackbench.analysis.error import lowpass, relative_error
from trackbench.analysis.reference import ReferenceStop, reference_stop
from trackbench.contracts.channels import COLUMN
from trackbench.contracts.plans import StopWindow
from trackbench.worker.loop import LoopSettings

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
RESPONSE_S = 0.3  # a brake's torque has answered a command step within this (0.1 s pressure lag)
VERDICT_CHANNELS = ("left_torque", "right_torque", "speed")  # the paper's Table 3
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
    step = window.step
    return reference_stop(
        settings, step.road, step.pressure_mpa, window.initial_speed_rpm, brake_commands(rows)
    )


def command_lag(bench: np.ndarray, reference: np.ndarray, max_lag: int = MAX_LAG_SAMPLES) -> float:
    """Samples (fractional) by which `bench` trails `reference`: the shift that best overlays them.

    Least squares: the mean squared difference of bench[i + lag] and reference[i] over one span
    for each whole lag, and a parabola through the smallest and its neighbours for the fraction
    of a sample. The two series' independent noise adds the same to every lag's mean, so the
    edges, where a shift shows, decide (correlating the series' differences instead, as an
    earlier version did, weighs mostly the noise of the differences).
    """
    n = min(len(bench), len(reference)) - max_lag
    if n < max_lag:
        return 0.0
    ref = reference[:n]
    sse = [float(np.mean((bench[lag : lag + n] - ref) ** 2)) for lag in range(max_lag + 1)]
    k = int(np.argmin(sse))
    if 0 < k < max_lag:
        left, low, right = sse[k - 1], sse[k], sse[k + 1]
        curvature = left - 2.0 * low + right
        if curvature > 0.0:
            return k + 0.5 * (left - right) / curvature
    return float(k)


def command_steps(commands: np.ndarray, spacing: int) -> list[int]:
    """Samples where the brake commands step, the stop's start first; steps closer than
    `spacing` to the one before (the two sides switching a few periods apart) count as one."""
    steps = [0]
    changed = np.flatnonzero(np.any(np.diff(commands, axis=0) != 0.0, axis=1)) + 1
    for k in changed.tolist():
        if k - steps[-1] >= spacing:
            steps.append(k)
    return steps


def aligned_positions(
    bench: np.ndarray, reference: np.ndarray, commands: np.ndarray, period_s: float
) -> np.ndarray:
    """Where to read the bench for each reference sample: i + the lag of the command acting there.

    Each brake command reaches the brakes after its own latency. The bench runs on its own clock,
    so whether its answer shows in the worker's next sample or the one after depends on where the
    two clocks stand when the command is sent: in one paper stop over CAN the mechanical brake's
    onset came one period late and the retarder's release two. At the onset the torque rises by
    some 45 N·m/ms, so one lag for the whole stop put up to 3.7 % of E there that is link phase,
    not load simulation. Each command's lag is measured on the reference's answer to it, from
    just before the step (a retarder answers in the step's own sample) to `RESPONSE_S` after; it
    holds from midway after the step before to midway before the next. A step the torque does not
    answer by more than the meter's noise (MEANINGFUL_PEAK) takes the median lag of those it does
    (the whole stop's, if none).
    """
    n = min(len(bench), len(reference), len(commands))
    smooth = lowpass(reference[:n], 1.0 / period_s)  # to tell an answer from the meter's noise
    response = max(4 * MAX_LAG_SAMPLES, round(RESPONSE_S / period_s))
    steps = command_steps(commands[:n], response)
    lags: list[float | None] = []
    for step in steps:
        window = slice(max(0, step - MAX_LAG_SAMPLES), min(n, step + response))
        answered = np.ptp(smooth[window]) > MEANINGFUL_PEAK["torque"]
        lags.append(command_lag(bench[window], reference[window]) if answered else None)
    known = [lag for lag in lags if lag is not None]
    usual = float(np.median(known)) if known else command_lag(bench, reference)
    positions = np.arange(n, dtype=np.float64)
    bounds = [0, *((a + b) // 2 for a, b in itertools.pairwise(steps)), n]
    for k, lag in enumerate(lags):
        positions[bounds[k] : bounds[k + 1]] += usual if lag is None else lag
    beyond = np.flatnonzero(positions > n - 1)
    return positions[: beyond[0]] if beyond.size else positions


def read_at(x: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """x at fractional sample positions (linear interpolation)."""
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
    """E of one stop: bench samples [first, last) against the reference, each brake command's
    answer aligned on its own (`aligned_positions`)."""
    rows = data[first:last]
    rate = 1.0 / period_s
    positions = aligned_positions(
        rows[:, COLUMN["brake_torque_nm_left"]] + rows[:, COLUMN["brake_torque_nm_right"]],
        reference.brake_torque_nm_left + reference.brake_torque_nm_right,
        brake_commands(rows),
        period_s,
    )

    def col(name: str) -> np.ndarray:
        return read_at(rows[:, COLUMN[name]], positions)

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
        results.append(
            compare_stop(
                data,
                window.first_sample,
                window.last_sample,
                simulated_reference(data, window, settings),
                settings.period_s,
                settings.axle,
            )
        )
    return results
