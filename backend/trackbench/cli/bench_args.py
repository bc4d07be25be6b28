"""The bench's arguments several commands share (`run`, `twin`, `loadsim`): one definition of
each, so that their choices and help cannot drift apart."""

from __future__ import annotations

import argparse

from trackbench.loadsim import VARIANTS
from trackbench.loadsim.pairs import AXLE_LAYOUTS


def add_variant(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--variant",
        choices=VARIANTS,
        default="d",
        help="load-simulation controller: a PI, b + torque feedforward, c + compensation "
        "module, d + compensator (default d, the paper's choice)",
    )


def add_axle(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--axle",
        choices=AXLE_LAYOUTS,
        default="rigid",
        help="the bench's sides: joined by the hard axle (default) or independent",
    )
