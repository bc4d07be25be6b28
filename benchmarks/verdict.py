"""The verdict (issue 13): Table 3 on the twin as built, and twins with known defects.

Each case runs the paper plan as a dry run (bit for bit the lockstep run over CAN, the bench
suite shows) against a twin whose truth is the default with one defect, and prints the figure
that defect should move beside what the physics predicts for it:

- a brake-side defect (pads, valve, retarder, fade): a perfect load simulation reproduces the
  vehicle with the bench's brakes, so the prediction is the reference computed with the defect's
  brakes against the nominal reference, both driven by the run's own commands;
- a torque meter's delay d: the nominal reference against itself, d later;
- a bench-side defect (flywheels, shaft): the speed loop absorbs it, so the verdict's channels
  must not move; the flywheels show in the rig's inertia fit (the error × their share of J), the
  shaft in the chamber torque (issue 14's subject).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from benchmarks.report import Figure
from trackbench.analysis.error import relative_error
from trackbench.analysis.reference import simulated_reference
from trackbench.analysis.stop_result import ACCEPTANCE_LIMIT, TABLE3, VERDICT_CHANNELS, StopResult
from trackbench.analysis.stops import analyse_run
from trackbench.bench.truth import TwinTruth
from trackbench.physics.brakes import BrakeSystem
from trackbench.worker.plan import paper_plan
from trackbench.worker.run import RunResult, dry_run
from trackbench.worker.settings import LoopSettings

TORQUES = ("left_torque", "right_torque")


@dataclass(frozen=True)
class Case:
    """A run of the paper plan against one truth, and its Table 3."""

    truth: TwinTruth
    result: RunResult
    stops: list[StopResult]

    @classmethod
    def run(cls, truth: TwinTruth) -> Case:
        settings = LoopSettings(twin=truth)
        result = dry_run(paper_plan(), settings)
        stops = analyse_run(result.data, result.stops, settings, lag_s=result.link_lag_s)
        return cls(truth, result, stops)

    def worst(self, channels: tuple[str, ...]) -> float:
        return max(s.e_max[c] or float("inf") for s in self.stops for c in channels)

    @property
    def fails(self) -> int:
        return sum(s.verdict == "fail" for s in self.stops)

    def attributed(self, words: str) -> int:
        return sum(words in s.attribution for s in self.stops)

    def summary(self) -> str:
        return (
            f"torque {100 * self.worst(TORQUES):.2f} %, speed {100 * self.worst(('speed',)):.2f} %;"
            f" {self.fails}/{len(self.stops)} stops fail"
        )


def predicted(case: Case, brakes: BrakeSystem | None = None, delay_s: float = 0.0) -> float:
    """Worst torque E over the stops of a perfect bench with this defect: the reference with
    `brakes`, or the nominal reference `delay_s` late, against the nominal reference."""
    settings = LoopSettings()
    worst = 0.0
    for window in case.result.stops:
        nominal = simulated_reference(case.result.data, window, settings)
        if brakes is not None:
            faulty = simulated_reference(
                case.result.data, window, dataclasses.replace(settings, brakes=brakes)
            )
        for side in ("left", "right"):
            ref = getattr(nominal, f"brake_torque_nm_{side}")
            if brakes is not None:
                bench = getattr(faulty, f"brake_torque_nm_{side}")[: len(ref)]
            else:
                shift = round(delay_s / settings.period_s)
                bench = np.concatenate([np.zeros(shift), ref[: len(ref) - shift]])
            n = min(len(ref), len(bench))
            worst = max(worst, relative_error(bench[:n], ref[:n], 1.0 / settings.period_s).e_max)
    return worst


def default_table3(default: Case, nominal: Case) -> Iterator[Figure]:
    """Every cell of the default truth's Table 3 within the limit, beside the paper's figure
    and the perfect bench's (the nominal truth)."""
    for channel in VERDICT_CHANNELS:
        cells = " ".join(
            f"{s.road[:3]}{s.pressure_mpa:g}:{100 * (s.e_max[channel] or float('nan')):.2f}"
            f"/{100 * (TABLE3[s.road][channel]):.1f}"
            for s in default.stops
        )
        yield Figure(
            f"Table 3 E_max {channel}, default truth, worst of {len(default.stops)}",
            100 * default.worst((channel,)),
            "%",
            100 * ACCEPTANCE_LIMIT,
            note=f"cell: ours/paper's {cells}; perfect bench (nominal truth) "
            f"{100 * nominal.worst((channel,)):.2f} %",
        )


def delay_cases(default: Case) -> Iterator[Figure]:
    meter = Case.run(default.truth.with_changes({"torque_meter_delay_s": 0.01}))
    late = [s.fitted_lag_s["left_torque"] or 0.0 for s in meter.stops]
    yield Figure(
        "torque meter +10 ms: torque E_max (must fail)",
        100 * meter.worst(TORQUES),
        "%",
        100 * ACCEPTANCE_LIMIT,
        better="higher",
        note=f"predicted {100 * predicted(default, delay_s=0.01):.1f} % (the reference 10 ms "
        f"late against itself); {meter.summary()}; attributed to a delay in "
        f"{meter.attributed('trail the reference')}/{len(meter.stops)}",
    )
    yield Figure(
        "… the lag it reports (fitted, not applied), median",
        1e3 * float(np.median(late)),
        "ms",
        9.0,
        better="higher",
        note=f"injected 10 ms + the link's {1e3 * meter.result.link_lag_s:g} ms; "
        f"applied: the link's only; range {1e3 * min(late):.1f}–{1e3 * max(late):.1f} ms",
    )
    valve = Case.run(default.truth.with_changes({"pressure_dead_time_s": 0.02}))
    brakes = BrakeSystem(pressure_dead_time_s=0.02)
    yield Figure(
        "valve dead time 20 ms (model 10 ms): torque E_max (must fail)",
        100 * valve.worst(TORQUES),
        "%",
        100 * ACCEPTANCE_LIMIT,
        better="higher",
        note=f"predicted {100 * predicted(default, brakes):.1f} %; {valve.summary()}; "
        f"attributed to a delay in {valve.attributed('trail the reference')}/{len(valve.stops)}",
    )


def brake_cases(default: Case) -> Iterator[Figure]:
    cases: list[tuple[str, dict[str, float], BrakeSystem, Callable[[Case], str]]] = [
        (
            "pads +10 %",
            {"brake_mu_scale": 1.1},
            BrakeSystem(pad_friction=0.44),
            lambda c: (
                f"brake check {_brake_range(c)}; attributed to the brake model in "
                f"{c.attributed('brake model')}/{len(c.stops)}"
            ),
        ),
        (
            "retarder τ 80 ms (model 40 ms)",
            {"retarder_time_constant_s": 0.08},
            BrakeSystem(retarder_time_constant_s=0.08),
            lambda c: f"fitted lag up to {1e3 * _max_lag(c):.1f} ms",
        ),
        (
            "fade from 300 °C (model 450 °C)",
            {"fade_onset_c": 300.0},
            BrakeSystem(fade_onset_c=300.0),
            lambda c: (
                f"brake check {_brake_range(c)}; attributed to the brake model in "
                f"{c.attributed('brake model')}/{len(c.stops)}"
            ),
        ),
    ]
    for label, change, brakes, detail in cases:
        case = Case.run(default.truth.with_changes(change))
        yield Figure(
            f"{label}: torque E_max (must fail)",
            100 * case.worst(TORQUES),
            "%",
            100 * ACCEPTANCE_LIMIT,
            better="higher",
            note=f"predicted {100 * predicted(default, brakes):.1f} % (the vehicle with these "
            f"brakes against the nominal one); {case.summary()}; {detail(case)}",
        )


def bench_cases(default: Case) -> Iterator[Figure]:
    verdict = default.worst(VERDICT_CHANNELS)
    for scale in (0.5, 2.0):
        case = Case.run(default.truth.with_changes({"shaft_stiffness_scale": scale}))
        chamber = max(s.e_max["chamber_torque"] or 0.0 for s in case.stops)
        yield Figure(
            f"shaft stiffness ×{scale:g}: change of the verdict's worst E",
            100 * abs(case.worst(VERDICT_CHANNELS) - verdict),
            "%",
            0.2,
            note=f"predicted 0: the shaft carries only the sides' difference; {case.summary()}; "
            f"it moves the chamber torque: E_max {100 * chamber:.0f} % (default "
            f"{100 * max(s.e_max['chamber_torque'] or 0.0 for s in default.stops):.0f} %, "
            "issue 14)",
        )
    bench = LoopSettings().bench
    share = sum(bench.flywheels_kgm2) / (bench.base_inertia_kgm2 + sum(bench.flywheels_kgm2))
    case = Case.run(default.truth.with_changes({"flywheel_inertia_scale": 1.05}))
    fits = [s.fidelity.rig_inertia_error for s in case.stops if s.fidelity]
    rig = float(np.median([f for f in fits if f is not None]))
    yield Figure(
        "flywheels +5 %: the rig's inertia fit, median",
        100 * rig,
        "%",
        100 * 0.9 * 0.05 * share,
        better="higher",
        note=f"predicted +{100 * 0.05 * share:.2f} % (5 % × the flywheels' share {share:.3f} "
        f"of J); the vehicle's inertia as the brakes felt it: "
        f"{100 * max(abs(s.fidelity.inertia_error or 0) for s in case.stops if s.fidelity):.2f} "
        f"% (the speed loop absorbs it); {case.summary()}",
    )


def _brake_range(case: Case) -> str:
    values = [d for s in case.stops for d in s.brake_model.values() if d is not None]
    return f"{100 * min(values):+.1f}…{100 * max(values):+.1f} %"


def _max_lag(case: Case) -> float:
    return max(v or 0.0 for s in case.stops for v in s.fitted_lag_s.values())


def figures() -> Iterator[Figure]:
    default = Case.run(TwinTruth())
    nominal = Case.run(TwinTruth.nominal())
    yield from default_table3(default, nominal)
    yield from delay_cases(default)
    yield from brake_cases(default)
    yield from bench_cases(default)
