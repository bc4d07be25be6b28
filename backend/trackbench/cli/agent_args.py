"""The arguments of `trackbench agent` (its body: cli/agent.py, imported when it runs)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from trackbench.cli.lazy import lazy
from trackbench.contracts.wire import SERVICE_TIMEOUT_S


def add_subparser(commands: argparse._SubParsersAction[Any]) -> None:
    agent = commands.add_parser("agent", help="serve this PC's bench to a TrackBench service")
    agent.add_argument("--service", required=True, help="the service's URL: https://host:port")
    agent.add_argument("--bus", help="the bench's bus (key=value,…); unset: an embedded twin")
    agent.add_argument("--axle", choices=("rigid", "independent"), default="rigid")
    agent.add_argument(
        "--spool-dir", type=Path, default=Path("agent-spool"), help="runs kept until delivered"
    )
    agent.add_argument(
        "--service-timeout",
        type=float,
        default=SERVICE_TIMEOUT_S,
        help=f"s without the service before a run is stopped safely (default {SERVICE_TIMEOUT_S})",
    )
    agent.set_defaults(func=lazy("trackbench.cli.agent", "run_agent"), prog=agent.prog)
