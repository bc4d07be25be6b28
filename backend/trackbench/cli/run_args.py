"""The arguments of `trackbench run` (its body: cli/run.py, imported when it runs)."""

from __future__ import annotations

import argparse
from typing import Any

from trackbench.cli.bench_args import add_axle, add_variant
from trackbench.cli.lazy import lazy
from trackbench.cli.truth_args import add_truth_arguments
from trackbench.worker.settings import CLOCKS, PACES


def add_subparser(commands: argparse._SubParsersAction[Any]) -> None:
    run = commands.add_parser("run", help="run a test plan on the bench (default: the twin)")
    run.add_argument("--plan", required=True, help="a built-in plan (paper) or a JSON plan file")
    run.add_argument(
        "--dry-run",
        action="store_true",
        help="against the twin's model in this process, as fast as the CPU allows",
    )
    run.add_argument(
        "--bus", help="the bench's bus (key=value,… or .json); default: start the twin"
    )
    add_variant(run)
    add_axle(run)
    run.add_argument(
        "--reference",
        metavar="FILE.csv",
        help="a vehicle measurement to compare with instead of the simulated vehicle "
        "(columns stop, t_s, speed_rpm_left/right, brake_torque_nm_left/right)",
    )
    run.add_argument(
        "--period-s",
        type=float,
        default=0.001,
        help="control period, 0.0001 to 0.01 s (default 0.001)",
    )
    run.add_argument("--stops", help="run only these stops of the plan, numbered from 1 (e.g. 1,3)")
    run.add_argument(
        "--clock",
        choices=CLOCKS,
        help="lockstep (default with the twin): the twin steps with the worker, so a host stall "
        "pauses both; realtime (always with --bus): the bench's own clock",
    )
    run.add_argument(
        "--pace",
        choices=PACES,
        default="realtime",
        help="lockstep only: realtime (default) paces the run to the wall clock, max runs it as "
        "fast as the CAN round trip allows",
    )
    run.add_argument(
        "--seed", type=int, default=0, help="the twin's sensor noise seed (lockstep, dry run)"
    )
    add_truth_arguments(run)
    run.add_argument("--json", action="store_true", help="print one JSON object")
    run.set_defaults(func=lazy("trackbench.cli.run", "run_plan"), prog=run.prog)
