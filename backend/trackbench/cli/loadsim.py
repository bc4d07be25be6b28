"""`trackbench loadsim`: the load simulation offline — summary, CSV and a Fig. 23 plot.

`--bench axle` (the default for the stop) runs both sides on the hard-axle bench (`AxleLoop`);
`--bench single` one side (`--side`) on one spindle, as ramp and square always do.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any

from trackbench.analysis import relative_error
from trackbench.analysis.offline import axle_summary, summary
from trackbench.cli.errors import UsageError
from trackbench.cli.loadsim_sweep import SweepProgress, pressures, sweep_table
from trackbench.loadsim import LoadSimRun, RunConfig, simulate
from trackbench.loadsim.runner import AxleRun, simulate_axle

CSV_COLUMNS = (
    "t_s",
    "brake_torque_nm",
    "omega_vehicle_rad_s",
    "omega_bench_rad_s",
    "motor_torque_nm",
    "flywheel_inertia_kgm2",
)
# --bench axle: brake and motor torque above are both sides summed, the bench speed their mean
AXLE_COLUMNS = (
    "brake_torque_left_nm",
    "brake_torque_right_nm",
    "motor_torque_left_nm",
    "motor_torque_right_nm",
    "chamber_torque_nm",
    "transfer_torque_nm",
)


def _layout(args: argparse.Namespace) -> str:
    if args.bench is None:
        return "axle" if args.input == "stop" else "single"
    if args.bench == "axle" and args.input != "stop":
        raise UsageError(f"--bench axle: runs the stop only; {args.input} is a one-side input")
    return str(args.bench)


def _config(args: argparse.Namespace, pressure_mpa: float) -> RunConfig:
    return RunConfig(
        input=args.input,
        variant=args.variant,
        pressure_mpa=pressure_mpa,
        side=int(args.side),
        flywheels=args.flywheels,
        layout="axle" if _layout(args) == "axle" else "single",
    )


def _simulated(config: RunConfig) -> LoadSimRun | AxleRun:
    return simulate_axle(config) if config.layout == "axle" else simulate(config)


def _report(result: LoadSimRun | AxleRun) -> dict[str, Any]:
    return axle_summary(result) if isinstance(result, AxleRun) else summary(result)


def run(args: argparse.Namespace) -> int:
    chosen = pressures(args.pressure_mpa)
    if len(chosen) > 1:
        return _sweep(args, chosen)
    config = _config(args, chosen[0])
    outputs = [Path(p) for p in (args.out, args.plot) if p]
    for path in outputs:
        if not path.parent.is_dir():
            raise UsageError(f"cannot write {str(path)!r}: its directory does not exist")
    result = _simulated(config)
    if args.out:
        write_csv(result, Path(args.out))
    if args.plot:
        write_plot(result, Path(args.plot))
    json.dump(_report(result), sys.stdout, allow_nan=False)
    sys.stdout.write("\n")
    return 0


def _sweep(args: argparse.Namespace, chosen: tuple[float, ...]) -> int:
    """The stop at each pressure: a table (progress on a terminal), or --json a list."""
    if args.out or args.plot:
        raise UsageError("--out and --plot write one stop: give --pressure-mpa one pressure")
    if args.input != "stop":
        raise UsageError(f"--pressure-mpa: a sweep runs the stop; {args.input} has no pressure")
    shown = None if args.json or not sys.stderr.isatty() else SweepProgress(len(chosen), sys.stderr)
    reports = []
    for number, pressure in enumerate(chosen, start=1):
        if shown is not None:
            shown.stop(number, pressure)
        reports.append(_report(_simulated(_config(args, pressure))))
    if shown is not None:
        shown.done()
    if args.json:
        json.dump(reports, sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print(sweep_table(reports))
    return 0


def write_csv(run: LoadSimRun | AxleRun, path: Path) -> None:
    """The series, one row per period: CSV_COLUMNS, and AXLE_COLUMNS after them for the axle."""
    flywheel = run.choice.inertia_kgm2 - run.config.bench.base_inertia_kgm2
    if isinstance(run, AxleRun):
        head = [run.torque_left_nm + run.torque_right_nm, run.motor_left_nm + run.motor_right_nm]
        tail = [
            run.torque_left_nm,
            run.torque_right_nm,
            run.motor_left_nm,
            run.motor_right_nm,
            run.chamber_torque_nm,
            run.transfer_torque_nm,
        ]
    else:
        head, tail = [run.brake_torque_nm, run.motor_torque_nm], []
    columns = [run.t_s, head[0], run.omega_vehicle_rad_s, run.omega_bench_rad_s, head[1]]
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(CSV_COLUMNS + (AXLE_COLUMNS if tail else ()))
        for row, extra in zip(
            zip(*(c.tolist() for c in columns), strict=True),
            zip(*(c.tolist() for c in tail), strict=True) if tail else ((),) * run.t_s.size,
            strict=True,
        ):
            writer.writerow(
                (*(f"{x:.9g}" for x in row), f"{flywheel:g}", *(f"{x:.9g}" for x in extra))
            )


def write_plot(run: LoadSimRun | AxleRun, path: Path) -> None:
    """Fig. 23 style: vehicle and bench speed over time, and the speed error E below."""
    from plotly.subplots import make_subplots  # noqa: PLC0415 (only when asked: it is slow to import)

    error = relative_error(
        run.omega_bench_rad_s, run.omega_vehicle_rad_s, 1.0 / run.config.bench.period_s
    )
    fig = make_subplots(
        rows=2,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.08,
        subplot_titles=("spindle speed", "speed error E (masked near zero)"),
    )
    t = run.t_s
    fig.add_scatter(x=t, y=run.omega_vehicle_rad_s, name="vehicle ω_em", row=1, col=1)
    fig.add_scatter(x=t, y=run.omega_bench_rad_s, name="bench ω (measured)", row=1, col=1)
    fig.add_scatter(x=t, y=100.0 * error.error, name="E", row=2, col=1)
    cfg = run.config
    fig.update_layout(
        title=f"load simulation: {cfg.input}, variant ({cfg.variant}), "
        + ("hard-axle bench" if isinstance(run, AxleRun) else f"side {cfg.side}")
        + (f", {cfg.pressure_mpa:g} MPa" if cfg.input == "stop" else "")
        + f" — E_max {100.0 * error.e_max:.3f} %, {error.masked} samples masked"
    )
    fig.update_yaxes(title_text="rad/s", row=1, col=1)
    fig.update_yaxes(title_text="%", row=2, col=1)
    fig.update_xaxes(title_text="t (s)", row=2, col=1)
    fig.write_html(str(path), include_plotlyjs=True, full_html=True)
