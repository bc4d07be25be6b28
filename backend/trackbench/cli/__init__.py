"""The `trackbench` command: one module per sub-command, each with `add_subparser`; a command
whose body needs the API, the store or the analysis keeps its arguments in `<command>_args.py`
and is imported only when it runs (cli/lazy.py: a worker or twin process imports this package).

Bad arguments or input exit 2 with one sentence on stderr; nothing else reaches stdout.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from trackbench import __version__
from trackbench.cli import agent_args, hub, loadsim_args, model, run_args, serve_args, twin
from trackbench.cli.errors import EXIT_USAGE, UsageError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="trackbench", description="Operate a tracked-vehicle brake test bench.")
    parser.add_argument("--version", action="version", version=f"trackbench {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    model.add_subparser(commands)
    loadsim_args.add_subparser(commands)
    twin.add_subparser(commands)
    run_args.add_subparser(commands)
    hub.add_subparser(commands)
    serve_args.add_subparser(commands)
    agent_args.add_subparser(commands)
    return parser


# The processes a command starts (a run's worker, the twin, the service's compute pool) run BLAS
# on one thread: their matrices are the shaft observer's 5×5, and OpenBLAS's idle threads spin
# for ≈ 0.1 s of a core after each call (measured: 0.103 s of CPU asleep after the observer's
# gain, 0.001 s on one thread), the core the twin or the service needs while the loop runs.
BLAS_THREADS = "1"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the process exit code."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", BLAS_THREADS)  # a user's own setting stands
    args = build_parser().parse_args(argv)
    try:
        code: int = args.func(args)
    except UsageError as exc:
        print(f"{args.prog}: {exc}", file=sys.stderr)
        return EXIT_USAGE
    return code
