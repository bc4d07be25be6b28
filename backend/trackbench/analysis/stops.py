"""The Table 3 of a run: per stop, both of the paper's questions, and what the figures rest on.

Each brake step of a run is one stop, answered twice (issue 13):

- **vehicle equivalence** (the paper's Section 5.3 and Table 3, the verdict): the bench's series
  against the reference — what the vehicle does with the brakes' nominal model driven by the
  same commands (reference.py), or an imported measurement — channel by channel with
  `error.relative_error` (physics.md §5): left brake torque, right brake torque, wheel speed (the
  worse spindle), and the chamber torque against the model's T_d (reported, not judged);
- **load-simulation fidelity**: the bench's spindle speed against the worker's own emulated
  vehicle (the recorded targets, driven by the measured torques), and the inertia the brakes
  felt on the bench against the vehicle's.

The bench's series are read one link latency later than the reference's: the latency the loop
measured (`BenchLoop.link_lag_s`: one period in lockstep; a period and the frames' age on the
bench's own clock), never fitted on the scored signal, at most `MAX_LAG_PERIODS`. E is also given
without it. A lag fitted on each torque (least squares, up to `FIT_BOUND_S`) is reported beside it
and not applied: a sensor's delay or brake dynamics the model lacks show there. And the brakes are
checked against their own model (`brake_model`): the measured torque against the nominal model at
the measured line pressure and speed. Where that, not the load simulation, is what differs, the
stop's `attribution` says so: E then measures the brake model's calibration.

The row these fill and its rules (verdict, attribution) are stop_result.py's; a recorded stop's
reference is built in reference.py.
"""

from __future__ import annotations

import math

import numpy as np

from trackbench.analysis.error import FLOOR_FRACTION, relative_error
from trackbench.analysis.inertia import equivalent_inertia
from trackbench.analysis.reference import ReferenceStop, simulated_reference
from trackbench.analysis.stop_result import ChannelError, Fidelity, StopResult
from trackbench.contracts.channels import COLUMN
from trackbench.contracts.plans import StopWindow
from trackbench.physics import brakes as brk
from trackbench.physics.brakes import PA_PER_MPA, RPM_PER_RAD_S, BrakeSystem
from trackbench.worker.settings import LoopSettings

#: Below these peaks a reference is sensor noise, and E would divide noise by noise.
MEANINGFUL_PEAK = {"torque": 50.0, "speed": 10.0}  # N·m (10× the meter's noise), rpm
MAX_LAG_PERIODS = 3  # issue 13: a link latency beyond three periods is no latency but a fault
FIT_BOUND_S = 0.1  # the reported fit looks this far: a sensor delay of tens of ms shows
SIDES = ("left", "right")


def command_lag(bench: np.ndarray, reference: np.ndarray, max_lag: int) -> float:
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


def read_at(x: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """x at fractional sample positions (linear interpolation)."""
    return np.asarray(np.interp(positions, np.arange(len(x), dtype=np.float64), x))


def _channel(
    bench: np.ndarray,
    unaligned: np.ndarray,
    reference: np.ndarray,
    rate_hz: float,
    kind: str,
    lag_s: float,
) -> ChannelError:
    n = min(len(bench), len(unaligned), len(reference))
    if n < 64:
        return ChannelError(None, 0, 0, "stop too short to compare", lag_s=lag_s)
    bench, unaligned, reference = bench[:n], unaligned[:n], reference[:n]
    err = relative_error(bench, reference, rate_hz)
    rms, peak = _number(err.difference_rms), _number(err.difference_peak)
    if np.max(np.abs(reference)) < MEANINGFUL_PEAK[kind]:
        note = "reference within sensor noise throughout"
        return ChannelError(
            None, n, err.removed, note, lag_s=lag_s, difference_rms=rms, difference_peak=peak
        )
    raw = relative_error(unaligned, reference, rate_hz)
    return ChannelError(
        _number(err.e_max),
        err.masked,
        err.removed,
        rms=_number(err.rms_error),
        e_max_unaligned=_number(raw.e_max),
        lag_s=lag_s,
        difference_rms=rms,
        difference_peak=peak,
    )


def _number(x: float) -> float | None:
    return None if math.isnan(x) else x


def compare_stop(
    rows: np.ndarray,
    reference: ReferenceStop,
    settings: LoopSettings,
    lag_s: float,
    reference_kind: str = "nominal models",
) -> StopResult:
    """Both questions for one stop's recorded `rows` (the first one the brake's start)."""
    period = settings.period_s
    rate = 1.0 / period
    lag_s = min(lag_s, MAX_LAG_PERIODS * period)
    positions = np.arange(len(rows), dtype=np.float64) + lag_s / period
    positions = positions[positions <= len(rows) - 1]

    def col(name: str) -> np.ndarray:
        return read_at(rows[:, COLUMN[name]], positions)

    def pair(name: str, ref: np.ndarray, kind: str) -> ChannelError:
        return _channel(col(name), rows[:, COLUMN[name]], ref, rate, kind, lag_s)

    speed = [
        pair(f"speed_rpm_{side}", getattr(reference, f"speed_rpm_{side}"), "speed")
        for side in SIDES
    ]
    channels = {
        "left_torque": pair("brake_torque_nm_left", reference.brake_torque_nm_left, "torque"),
        "right_torque": pair("brake_torque_nm_right", reference.brake_torque_nm_right, "torque"),
        "speed": max(speed, key=lambda ch: -1.0 if ch.e_max is None else ch.e_max),
        "chamber_torque": pair("chamber_torque_nm", reference.transfer_torque_nm, "torque")
        if settings.axle == "rigid"
        else ChannelError(None, 0, 0, "independent sides: no axle carries T_d"),
    }
    bound = round(FIT_BOUND_S / period)
    fitted = {
        f"{side}_torque": command_lag(
            rows[:, COLUMN[f"brake_torque_nm_{side}"]],
            getattr(reference, f"brake_torque_nm_{side}"),
            bound,
        )
        for side in SIDES
    }
    return StopResult(
        reference.road.kind,
        reference.pressure_mpa,
        channels,
        fidelity(rows, settings),
        {side: brake_model_deviation(rows, side, settings.brakes) for side in SIDES},
        {k: v * period for k, v in fitted.items()},
        {k: v >= bound for k, v in fitted.items()},
        reference_kind,
    )


def fidelity(rows: np.ndarray, settings: LoopSettings) -> Fidelity | None:
    """The bench's speeds against the emulated vehicle's (recorded targets), the inertia the
    measured torques imply for each and for the rig, from the stop's start until the vehicle is
    slow, the time the loading motor spent at its limit, and the chamber torque against the
    vehicle's own T_d (recorded: transfer_torque_nm, read in the same period)."""
    target = rows[:, [COLUMN["target_rpm_left"], COLUMN["target_rpm_right"]]]
    model_on = np.all(np.isfinite(target), axis=1)
    rows, target = rows[model_on], target[model_on]
    if len(rows) < 64:
        return None
    errors = [
        relative_error(rows[:, COLUMN[f"speed_rpm_{side}"]], target[:, k], 1.0 / settings.period_s)
        for k, side in enumerate(SIDES)
    ]
    worst = max(errors, key=lambda e: -1.0 if math.isnan(e.e_max) else e.e_max)
    mean_target = target.mean(axis=1)
    rolling = mean_target >= FLOOR_FRACTION * np.max(mean_target)
    stop = int(np.argmin(rolling)) if not rolling.all() else len(rows)
    inertia = rig = None
    if stop >= 64:
        t = rows[:stop, COLUMN["t_s"]]
        brake = -_both(rows[:stop], "brake_torque_nm")
        bench = _both(rows[:stop], "speed_rpm") / (2.0 * RPM_PER_RAD_S)
        j_bench = equivalent_inertia(t, bench, brake)
        inertia = j_bench / equivalent_inertia(t, mean_target[:stop] / RPM_PER_RAD_S, brake) - 1.0
        motor = _both(rows[:stop], "motor_torque_nm")
        friction = 2.0 * np.array([settings.bench.friction.torque(w) for w in bench])
        engaged = settings.bench.inertia((True,) * len(settings.bench.flywheels_kgm2))
        rig = equivalent_inertia(t, bench, brake + motor + friction) / (2.0 * engaged) - 1.0
    chamber = None
    if settings.axle == "rigid":
        rate = 1.0 / settings.period_s
        own = rows[:, COLUMN["transfer_torque_nm"]]
        chamber = _channel(rows[:, COLUMN["chamber_torque_nm"]], own, own, rate, "torque", 0.0)
    return Fidelity(
        _number(worst.e_max),
        _number(worst.rms_error),
        inertia,
        rig,
        motor_at_limit_s(rows, settings),
        chamber.e_max if chamber else None,
        chamber.difference_rms if chamber else None,
    )


def _both(rows: np.ndarray, name: str) -> np.ndarray:
    """The left and right columns of `name` summed."""
    return np.asarray(rows[:, COLUMN[f"{name}_left"]] + rows[:, COLUMN[f"{name}_right"]])


def motor_at_limit_s(rows: np.ndarray, settings: LoopSettings) -> float:
    """Time (s) either side's motor command was at the drive's limit (torque or power) at its
    speed, within 1 %: where the bench cannot follow whatever the controller asks."""
    motor = settings.bench.motor
    at_limit = np.zeros(len(rows), dtype=bool)
    for side in SIDES:
        speed = np.abs(rows[:, COLUMN[f"speed_rpm_{side}"]]) / RPM_PER_RAD_S
        cap = np.minimum(motor.torque_limit_nm, motor.power_limit_w / np.maximum(speed, 1e-9))
        at_limit |= np.abs(rows[:, COLUMN[f"motor_cmd_nm_{side}"]]) >= 0.99 * cap
    return float(np.count_nonzero(at_limit) * settings.period_s)


def brake_model_deviation(rows: np.ndarray, side: str, brakes: BrakeSystem) -> float | None:
    """Σ measured torque / Σ the brake model's torque − 1 at the measured line pressure, speed
    and disc temperature and the commanded retarder excitation, where the model gives ≥ 10 % of
    its peak: how far the brake is from the model the reference uses."""
    speed = rows[:, COLUMN[f"speed_rpm_{side}"]] / RPM_PER_RAD_S
    pressure = rows[:, COLUMN[f"line_pressure_mpa_{side}"]] * PA_PER_MPA
    excitation = rows[:, COLUMN[f"retarder_cmd_pct_{side}"]] / 100.0
    disc = rows[:, COLUMN[f"disc_temp_c_{side}"]]
    model = np.array(
        [
            brk.retarder_torque(brakes, w, u) + brk.mechanical_torque(brakes, p, c)
            for w, p, u, c in zip(speed, pressure, excitation, disc, strict=True)
        ]
    )
    if not len(model) or np.max(model) < MEANINGFUL_PEAK["torque"]:
        return None
    kept = model >= FLOOR_FRACTION * np.max(model)
    measured = rows[kept, COLUMN[f"brake_torque_nm_{side}"]]
    return float(np.sum(measured) / np.sum(model[kept]) - 1.0)


def analyse_run(
    data: np.ndarray,
    stops: list[StopWindow],
    settings: LoopSettings,
    measured: dict[int, ReferenceStop] | None = None,
    lag_s: float | None = None,
) -> list[StopResult]:
    """Both questions for every stop that ran to its end, against the simulated reference, or
    against an imported vehicle measurement where `measured` has that stop (numbered from 1).
    `lag_s`: the link latency the loop measured (default one period, the lockstep clock's)."""
    lag = settings.period_s if lag_s is None else lag_s
    results = []
    for number, window in enumerate(stops, start=1):
        if window.last_sample <= window.first_sample:
            continue
        rows = data[window.first_sample : window.last_sample]
        if measured and number in measured:
            results.append(compare_stop(rows, measured[number], settings, lag, "measurement"))
        else:
            reference = simulated_reference(data, window, settings)
            results.append(compare_stop(rows, reference, settings, lag))
    return results
