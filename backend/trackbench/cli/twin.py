"""`trackbench twin`: the bench digital twin as its own process, hosting the loopback CAN hub.

The hub runs on an event loop in the twin's thread and the twin is its local node
(bench/twin_host.py); with `--bus` the twin joins another bus through python-can instead.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import selectors
import signal
import threading
import time
from collections.abc import Callable
from typing import Any

from trackbench.bench.bus import DEFAULT_CHANNEL, DEFAULT_HUB_PORT, BusConfig, hub_secret, open_bus
from trackbench.bench.errors import BenchError, BusConfigError
from trackbench.bench.hub import Hub
from trackbench.bench.port import CanPort, Port
from trackbench.bench.twin import TwinNode
from trackbench.bench.twin_faults import Fault
from trackbench.bench.twin_host import LocalPort, run_hosted
from trackbench.bench.twin_model import Axle, TwinModel, TwinParameters
from trackbench.cli.bench_args import add_axle
from trackbench.cli.errors import UsageError
from trackbench.cli.truth_args import add_truth_arguments, truth_from_args


def add_subparser(commands: argparse._SubParsersAction[Any]) -> None:
    twin = commands.add_parser("twin", help="run the bench digital twin (hosts the CAN hub)")
    twin.add_argument("--host", default="127.0.0.1", help="hub address, loopback only")
    twin.add_argument("--port", type=int, default=DEFAULT_HUB_PORT, help="hub port (0: any free)")
    twin.add_argument(
        "--bus", help="join this bus instead of hosting the hub (key=value,… or .json)"
    )
    add_axle(twin)
    twin.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="SPEC",
        help="kind=drop|delay|freeze|spike|silence|estop,target=…,at=S,duration=S,"
        "value=V (seconds after the first command); repeatable",
    )
    twin.add_argument("--duration-s", type=float, help="stop after this long (default: on signal)")
    twin.add_argument(
        "--seed", type=int, default=0, help="sensor noise seed (a lockstep run brings its own)"
    )
    twin.add_argument(
        "--clock",
        choices=("lockstep", "realtime"),
        default="lockstep",
        help="lockstep (default): a worker may ask the twin to step once per command; "
        "realtime: always on its own clock, as a real bench",
    )
    add_truth_arguments(twin)  # a lockstep run brings its own
    twin.add_argument(
        "--exit-with-parent",
        action="store_true",
        help="stop when the process that started the twin dies (the service's embedded twin)",
    )
    twin.set_defaults(func=run_twin, prog=twin.prog)


def _ready(config: BusConfig) -> None:
    print(json.dumps({"twin": "ready", "bus": config.describe()}), flush=True)


def _on_bus(
    text: str, make_node: Callable[[Port], TwinNode], until: Callable[[], bool]
) -> TwinNode:
    """The twin as one more node on a python-can bus (`--bus`)."""
    try:
        config = BusConfig.parse(text)
        bus = open_bus(config)
    except BenchError as exc:
        raise UsageError(str(exc)) from None
    _ready(config)
    node = make_node(CanPort(bus))
    try:
        node.run_until(until)
    finally:
        bus.shutdown()
    return node


def _hosting_hub(
    host: str, port: int, make_node: Callable[[Port], TwinNode], until: Callable[[], bool]
) -> TwinNode:
    """The twin with its hub on one event loop in this thread (bench/twin_host.py)."""
    # select(2) waits to the microsecond; epoll, asyncio's default, rounds up to the
    # millisecond, a whole period late for the twin's clock
    loop = asyncio.SelectorEventLoop(selectors.SelectSelector())
    try:
        hub = Hub(host, port, DEFAULT_CHANNEL, hub_secret())
        loop.run_until_complete(hub.serve())
    except (BusConfigError, OSError) as exc:
        loop.close()
        raise UsageError(f"--host/--port: {exc}") from None
    _ready(BusConfig.hub(hub.port, host))
    local = LocalPort(hub)
    node = make_node(local)
    try:
        run_hosted(node, local, loop, until)
    finally:
        loop.run_until_complete(hub.close())
        loop.close()
    return node


def _watch_parent(stop: threading.Event) -> None:
    """Set `stop` when this process is orphaned (its parent died, even by SIGKILL)."""
    parent = os.getppid()

    def watch() -> None:
        while not stop.wait(0.5):
            if os.getppid() != parent:
                stop.set()

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def run_twin(args: argparse.Namespace) -> int:
    try:
        faults = tuple(Fault.parse(spec) for spec in args.fault)
    except ValueError as exc:
        raise UsageError(f"--fault: {exc}") from None
    truth, seed = truth_from_args(args)
    params = TwinParameters(axle=Axle(mode=args.axle), seed=seed, truth=truth)
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    if args.exit_with_parent:
        _watch_parent(stop)
    lockstep = args.clock == "lockstep"

    def make_node(port: Port) -> TwinNode:
        return TwinNode(port, TwinModel(params), faults, lockstep=lockstep)

    end = time.perf_counter() + args.duration_s if args.duration_s else float("inf")

    def until() -> bool:
        return stop.is_set() or time.perf_counter() >= end

    if args.bus:
        node = _on_bus(args.bus, make_node, until)
    else:
        node = _hosting_hub(args.host, args.port, make_node, until)
    stats = node.stats
    print(
        json.dumps(
            {
                "twin": "stopped",
                "sent": stats.sent,
                "received": stats.received,
                "rejected": dict(node.port.rejected),
                "watchdog_trips": stats.watchdog_trips,
                "trip_silence_s": stats.trip_silence_s,
                "trip_own_gap_s": stats.trip_own_gap_s,
                "estops": stats.estops,
                "resets": stats.resets,
                "refused_resets": stats.refused_resets,
                "restarts": stats.restarts,
            }
        ),
        flush=True,
    )
    return 0
