"""`trackbench run --plan paper|FILE [--stops 1,3] [--dry-run] [--bus CONFIG] [--json]`: run a plan.

Without `--bus` the embedded bench twin is started as its own process on 127.0.0.1 and stopped
afterwards; it runs on the lockstep clock unless `--clock realtime` (a real bench, `--bus`, is
always realtime). Exit 0 when the run completed (pass or fail), 1 when it aborted, 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from trackbench.analysis.reference import MeasurementError, load_measurement
from trackbench.analysis.stop_result import (
    ACCEPTANCE_LIMIT,
    TABLE3,
    VERDICT_CHANNELS,
    StopResult,
)
from trackbench.analysis.stops import analyse_run
from trackbench.bench.bus import BusConfig
from trackbench.bench.embedded import embedded_twin
from trackbench.bench.errors import BenchError, BusConfigError
from trackbench.bench.truth import TwinTruth
from trackbench.cli.cells import CELL, beside_paper, percent
from trackbench.cli.errors import UsageError
from trackbench.cli.progress import Progress
from trackbench.cli.truth_args import truth_flags, truth_from_args
from trackbench.contracts.plans import Plan, PlanError
from trackbench.pacing import Clock, pacing_json
from trackbench.physics.validation import ParameterError
from trackbench.service.progress import step_estimates_s
from trackbench.worker.plan import load_plan, select_stops
from trackbench.worker.run import BenchRun, RunResult, dry_run
from trackbench.worker.settings import LoopSettings

EXIT_ABORTED = 1


def _run(
    args: argparse.Namespace, plan: Plan, settings: LoopSettings, bus: BusConfig | None
) -> RunResult:
    progress = _progress(args, plan, settings)
    on_chunk = progress.chunk if progress else None
    try:
        if args.dry_run:
            return dry_run(plan, settings, on_chunk)
        if bus is not None:
            return BenchRun(plan, settings, bus).collect(on_chunk)
        # on its own clock the twin keeps the truth it starts with; in lockstep the run sends it
        twin = [*truth_flags(settings.twin), "--seed", str(settings.seed)]
        with embedded_twin(args.axle, *twin) as config:
            return BenchRun(plan, settings, config).collect(on_chunk)
    finally:
        if progress:
            progress.done()


def _progress(args: argparse.Namespace, plan: Plan, settings: LoopSettings) -> Progress | None:
    """A progress line where a person watches a terminal; none for --json or a pipe."""
    if args.json or not sys.stderr.isatty():
        return None
    estimates = step_estimates_s(
        plan, settings.vehicle, settings.brakes, settings.bench, settings.axle
    )
    return Progress(plan, estimates, sys.stderr)


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else x


def summary(result: RunResult, stops: list[StopResult], twin: TwinTruth | None) -> dict[str, Any]:
    """The command's JSON object (issue 4 item 8); `twin`: the twin's truth (None: hardware)."""
    return {
        "outcome": result.outcome,
        "stops": [s.as_json() for s in stops],
        "loop": pacing_json(result.pacing, len(result.data)),
        "bus": {
            "load": _finite(result.bus_load),
            "frames_per_s": _finite(result.frames_per_s),
            "rejected": result.rejected,
        },
        "events": [e.as_json() for e in result.events if e.kind != "step"],
        "simulated_s": result.duration_s,
        "wall_s": result.wall_s,
        "twin": None if twin is None else twin.as_json(),
    }


def _cells(stop: dict[str, Any]) -> str:
    """E of each verdict channel with the paper's Table 3 figure for the road beside it (none
    for a road the paper did not test), then the chamber torque's E and RMS difference."""
    paper = TABLE3.get(stop["road"], {})
    cells = [beside_paper(stop["e_max"][name], paper.get(name)) for name in VERDICT_CHANNELS]
    rms = stop["difference_rms"]["chamber_torque"]
    chamber = percent(stop["e_max"]["chamber_torque"])
    cells.append(f"{chamber} {f'{rms:7.1f}' if rms is not None else '    n/a'}")
    return "  ".join(cells)


def _timing(data: dict[str, Any]) -> str:
    """The loop's and the bus's figures where they apply, and what a dry run has instead."""
    loop, bus = data["loop"], data["bus"]
    if loop["clock"] is None:
        speed = data["simulated_s"] / data["wall_s"] if data["wall_s"] > 0 else math.inf
        return (
            f"a dry run: {loop['periods']} periods in {data['wall_s']:.1f} s ({speed:.0f}× real "
            "time), in this process: no loop timing, no bus"
        )
    if loop["clock"] == "realtime":
        timing = f"loop p99 {loop['period_p99_us']:.0f} µs, {loop['deadline_misses']} misses"
    else:
        timing = f"lockstep at pace {loop['pace']}, {loop['stalls']} stalls"
    load = bus["load"]
    return timing + (f"; bus load {load:.1%}" if load is not None else "; bus load not measured")


def _table(data: dict[str, Any]) -> str:
    columns = ("left torque", "right torque", "speed", "chamber, RMS N·m")
    lines = [
        f"outcome: {data['outcome']}",
        "E_max per channel, the paper's Table 3 figure in brackets:",
        f"{'road':<13} {'p/MPa':>5}  " + "  ".join(c.ljust(CELL) for c in columns) + "  verdict",
    ]
    for stop in data["stops"]:
        lines.append(
            f"{stop['road']:<13} {stop['pressure_mpa']:5.1f}  {_cells(stop)}  {stop['verdict']}"
        )
    lines.append(f"limit {ACCEPTANCE_LIMIT:.0%}; {_timing(data)}")
    return "\n".join(lines)


def _stops(text: str | None) -> list[int]:
    if text is None:
        return []
    try:
        return [int(part) for part in text.split(",")]
    except ValueError:
        raise UsageError(f"--stops: expected stop numbers like 1,3, got {text!r}") from None


def _settings(args: argparse.Namespace) -> LoopSettings:
    if args.bus and args.clock == "lockstep":
        raise UsageError("--clock: a bench on --bus keeps its own clock: expected realtime")
    if args.bus and (args.twin_truth or args.twin_set):
        raise UsageError("--twin-set: a bench on --bus is real hardware: there is no twin to set")
    clock: Clock = args.clock or ("realtime" if args.bus else "lockstep")
    truth, seed = truth_from_args(args)
    try:
        return LoopSettings(
            variant=args.variant,
            axle=args.axle,
            period_s=args.period_s,
            clock=clock,
            pace=args.pace,
            seed=seed,
            twin=truth,
        )
    except ParameterError as exc:
        flag = {"period_s": "--period-s"}.get(exc.field, f"--{exc.field}")
        raise UsageError(f"{flag}: expected {exc.expected}, got {exc.got!r}") from None


def run_plan(args: argparse.Namespace) -> int:
    settings = _settings(args)
    try:
        plan = load_plan(args.plan)
        numbers = _stops(args.stops)
        if numbers:
            plan = select_stops(plan, numbers)
    except PlanError as exc:
        message = f"--stops: {exc.reason}" if exc.field == "stops" else f"--plan: {exc}"
        raise UsageError(message) from None
    try:
        bus = BusConfig.parse(args.bus) if args.bus else None
    except BusConfigError as exc:
        raise UsageError(f"--bus: {exc}") from None
    measured = None
    if args.reference:  # checked before the bench turns, not after
        roads = {k: (step.road, step.pressure_mpa) for k, step in enumerate(plan.stops, start=1)}
        try:
            measured = load_measurement(args.reference, roads, settings.period_s)
        except MeasurementError as exc:
            raise UsageError(f"--reference: {exc}") from None
    try:
        result = _run(args, plan, settings, bus)
    except BusConfigError as exc:
        raise UsageError(f"--bus: {exc}") from None
    except BenchError as exc:
        print(f"{args.prog}: {exc}", file=sys.stderr)
        return EXIT_ABORTED
    stops = analyse_run(result.data, result.stops, settings, measured, result.link_lag_s)
    data = summary(result, stops, None if bus else settings.twin)
    print(json.dumps(data, allow_nan=False) if args.json else _table(data))
    return 0 if result.outcome == "completed" else EXIT_ABORTED
