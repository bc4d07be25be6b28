"""`trackbench hub`: the loopback CAN hub alone, for nodes that all join it with `--bus` (the
twin hosts its own)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from trackbench.bench.bus import DEFAULT_CHANNEL, DEFAULT_HUB_PORT, HUB_SECRET_ENV, hub_secret
from trackbench.bench.errors import BusConfigError
from trackbench.bench.hub import serve
from trackbench.cli.errors import UsageError


def add_subparser(commands: argparse._SubParsersAction[Any]) -> None:
    hub = commands.add_parser(
        "hub",
        help="the socketcand-protocol CAN hub on 127.0.0.1",
        description=f"Clients must open <channel>.<secret> when {HUB_SECRET_ENV} is set.",
    )
    hub.add_argument("--host", default="127.0.0.1", help="loopback address to listen on")
    hub.add_argument("--port", type=int, default=DEFAULT_HUB_PORT, help="port (0: any free)")
    hub.add_argument("--channel", default=DEFAULT_CHANNEL)
    hub.set_defaults(func=run_hub, prog=hub.prog)


def run_hub(args: argparse.Namespace) -> int:
    def ready(port: int) -> None:
        print(json.dumps({"hub": "ready", "port": port}), flush=True)

    try:
        serve(args.host, args.port, args.channel, ready, hub_secret())
    except (BusConfigError, OSError) as exc:
        raise UsageError(f"--host/--port: {exc}") from None
    return 0
