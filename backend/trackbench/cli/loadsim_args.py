"""The arguments of `trackbench loadsim` (its body: cli/loadsim.py, imported when it runs)."""

from __future__ import annotations

import argparse
from typing import Any

from trackbench.cli.bench_args import add_variant
from trackbench.cli.lazy import lazy
from trackbench.loadsim import INPUTS


def add_subparser(commands: argparse._SubParsersAction[Any]) -> None:
    parser = commands.add_parser(
        "loadsim", help="simulate the bench following the vehicle (one side), print a summary"
    )
    parser.add_argument(
        "--input",
        choices=INPUTS,
        default="stop",
        help="ramp, square (Fig. 23) or the 1500 rpm stop (default)",
    )
    add_variant(parser)
    parser.add_argument(
        "--pressure-mpa",
        default="1",
        help="brake line pressure of the stop: 1, 2 or 3 (default 1); a list (1,3) or all "
        "sweeps them, with a table (or --json, a list of summaries)",
    )
    parser.add_argument(
        "--json", action="store_true", help="a sweep's summaries as JSON (one stop: always)"
    )
    parser.add_argument(
        "--side",
        choices=("1", "2"),
        default="1",
        help="--bench single: 1 the low-adhesion side, 2 the high (default 1)",
    )
    parser.add_argument(
        "--bench",
        choices=("axle", "single"),
        default=None,
        help="stop: axle, both sides on the hard-axle bench (default), or single, one side; "
        "ramp and square run on a single spindle",
    )
    parser.add_argument(
        "--flywheels",
        choices=("auto", "none"),
        default="auto",
        help="auto: least motor torque; none: J0 only",
    )
    parser.add_argument("--out", help="write the series as CSV to this file")
    parser.add_argument("--plot", help="write a self-contained plotly HTML figure to this file")
    parser.set_defaults(func=lazy("trackbench.cli.loadsim", "run"), prog=parser.prog)
