"""`trackbench model evaluate | simulate`: the vehicle model from the command line."""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from pathlib import Path
from typing import Any

from trackbench.cli.errors import UsageError
from trackbench.physics import (
    TABLE2_ROADS,
    BrakeSystem,
    BrakingRun,
    ModelRangeError,
    ParameterError,
    PressureProfile,
    Road,
    simulate_stop,
    speed_from_spindle_rpm,
)
from trackbench.physics.brakes import PA_PER_MPA
from trackbench.physics.contract import ContractError, evaluate_request, parse_vehicle


def add_subparser(commands: argparse._SubParsersAction[Any]) -> None:
    model = commands.add_parser("model", help="evaluate or simulate the vehicle model")
    actions = model.add_subparsers(dest="action", required=True, parser_class=type(model))

    evaluate = actions.add_parser(
        "evaluate", help="one quasi-static state: a JSON object in (file or stdin), one out"
    )
    evaluate.add_argument("input", nargs="?", help="JSON file (default: standard input)")
    evaluate.set_defaults(func=run_evaluate, prog=evaluate.prog)

    simulate = actions.add_parser("simulate", help="a time-domain stop, written as CSV or JSON")
    simulate.add_argument(
        "--road",
        choices=sorted(TABLE2_ROADS),
        default="horizontal",
        help="a Table 2 road (default horizontal)",
    )
    simulate.add_argument(
        "--phi",
        type=float,
        nargs=2,
        metavar=("PHI1", "PHI2"),
        help="adhesion of side 1 and side 2 (overrides the road's)",
    )
    simulate.add_argument("--alpha-deg", type=float, help="longitudinal slope (overrides)")
    simulate.add_argument("--beta-deg", type=float, help="lateral slope (overrides)")
    simulate.add_argument(
        "--pressure-mpa",
        type=float,
        default=1.0,
        help="brake line pressure command, held (default 1)",
    )
    simulate.add_argument(
        "--initial-spindle-rpm",
        type=float,
        default=1500.0,
        help="spindle speed at the start of braking (default 1500)",
    )
    simulate.add_argument("--dt-s", type=float, default=0.005, help="time step (default 0.005)")
    simulate.add_argument("--vehicle", help="JSON file of vehicle overrides (contract keys)")
    simulate.add_argument("--format", choices=("csv", "json"), default="csv")
    simulate.add_argument("--out", help="output file (default: standard output)")
    simulate.set_defaults(func=run_simulate, prog=simulate.prog)


def _read_json(path: str | None, what: str) -> object:
    try:
        text = Path(path).read_text(encoding="utf-8") if path else sys.stdin.read()
    except OSError as exc:
        raise UsageError(f"cannot read {what} {path!r}: {exc.strerror}") from None
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise UsageError(f"{what} is not valid JSON ({exc.msg} at line {exc.lineno})") from None


def _reject_constant(name: str) -> float:
    raise UsageError(f"input contains {name}, which is not a JSON number")


def run_evaluate(args: argparse.Namespace) -> int:
    request = _read_json(args.input, "input")
    try:
        result = evaluate_request(request)
    except ContractError as exc:
        raise UsageError(str(exc)) from None
    json.dump(result, sys.stdout, allow_nan=False)
    sys.stdout.write("\n")
    return 0


#: ParameterError fields of a simulation, as the options that set them.
_OPTIONS = {
    "phi": "--phi",
    "alpha_deg": "--alpha-deg",
    "beta_deg": "--beta-deg",
    "pressure_profile.pressures_mpa": "--pressure-mpa",
    "dt_s": "--dt-s",
}


def run_simulate(args: argparse.Namespace) -> int:
    try:
        vehicle = parse_vehicle(_read_json(args.vehicle, "vehicle file") if args.vehicle else {})
    except ContractError as exc:
        raise UsageError(str(exc)) from None
    rpm = args.initial_spindle_rpm
    if not (math.isfinite(rpm) and rpm > 0):
        raise UsageError(f"--initial-spindle-rpm: expected a positive speed in rpm, got {rpm!r}")
    preset = TABLE2_ROADS[args.road]
    try:
        road = Road(
            phi=tuple(args.phi) if args.phi else preset.phi,
            alpha_deg=preset.alpha_deg if args.alpha_deg is None else args.alpha_deg,
            beta_deg=preset.beta_deg if args.beta_deg is None else args.beta_deg,
        )
        profile = PressureProfile.constant(args.pressure_mpa)
        speed = speed_from_spindle_rpm(vehicle, rpm)
        run = simulate_stop(vehicle, road, BrakeSystem(), profile, speed, dt_s=args.dt_s)
    except ParameterError as exc:
        option = _OPTIONS.get(exc.field, exc.field)
        raise UsageError(f"{option}: expected {exc.expected}, got {exc.got!r}") from None
    except ModelRangeError as exc:
        raise UsageError(str(exc)) from None
    text = _to_json(run) if args.format == "json" else _to_csv(run)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


def columns(run: BrakingRun) -> dict[str, list[Any]]:
    """The run as named columns, SI units but for rpm and MPa (named so)."""
    cols: dict[str, Any] = {
        "t_s": run.t_s,
        "speed_mps": run.speed_mps,
        "yaw_rate_rad_s": run.yaw_rate_rad_s,
        "heading_rad": run.heading_rad,
    }
    per_side = {
        "wheel_speed{}_rad_s": run.wheel_speed_rad_s,
        "line_pressure{}_mpa": run.line_pressure_pa / PA_PER_MPA,
        "brake_torque{}_nm": run.brake_torque_nm,
        "locked{}": run.locked,
        "ground_brake_force{}_n": run.ground_brake_force_n,
        "resultant_force{}_n": run.resultant_force_n,
    }
    for name, values in per_side.items():
        for side in (0, 1):
            cols[name.format(side + 1)] = values[:, side]
    cols["radius_m"] = run.radius_m
    cols["transfer_torque_nm"] = run.transfer_torque_nm
    return {
        k: [None if isinstance(x, float) and math.isinf(x) else x for x in v.tolist()]
        for k, v in cols.items()
    }


def _to_json(run: BrakingRun) -> str:
    return json.dumps({"stopped": run.stopped, "columns": columns(run)}, allow_nan=False) + "\n"


def _to_csv(run: BrakingRun) -> str:
    cols = columns(run)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(cols)
    writer.writerows(zip(*cols.values(), strict=True))
    return buffer.getvalue()
