"""`--twin-truth` and `--twin-set`, shared by `trackbench run` and `trackbench twin`: how the
twin's hardware deviates from the nominal models (bench/truth.py)."""

from __future__ import annotations

import argparse

from trackbench.bench.truth import (
    FIELDS,
    TRUTHS,
    TwinTruth,
    parse_twin_set,
    run_seed,
    split_seed,
    truth_of,
)
from trackbench.cli.errors import UsageError
from trackbench.physics.validation import ParameterError


def add_truth_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--twin-truth",
        choices=tuple(TRUTHS),
        help="the twin's hardware: default (as built, within its tolerances) or nominal "
        "(exactly the controllers' and the reference's models)",
    )
    parser.add_argument(
        "--twin-set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="one deviation of the twin's hardware (repeatable); NAME one of "
        f"{', '.join(FIELDS)}, or seed (the sensors' noise, as --seed)",
    )


def truth_from_args(args: argparse.Namespace) -> tuple[TwinTruth, int]:
    """The truth and the noise seed the flags give (UsageError naming the field when bad)."""
    try:
        changes, seed = split_seed(parse_twin_set(args.twin_set))
        return truth_of(args.twin_truth or "default", changes), run_seed(args.seed, seed)
    except ParameterError as exc:
        raise UsageError(
            f"--twin-set: {exc.field}: expected {exc.expected}, got {exc.got!r}"
        ) from None


def truth_flags(truth: TwinTruth) -> list[str]:
    """Arguments that give a `trackbench twin` process `truth` (every field)."""
    return [f"--twin-set={name}={value!r}" for name, value in truth.as_json().items()]
