"""`trackbench twin`: the bench digital twin as its own process; it starts the loopback CAN hub.

On its own hub the twin speaks through bench/hub_client.py's HubPort (a period's frames in one
write); on any other bus (`--bus`) through python-can, as every other node.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import threading
from typing import Any

from trackbench.bench.bus import DEFAULT_HUB_PORT, BusConfig, open_bus
from trackbench.bench.errors import BenchError, BusConfigError
from trackbench.bench.hub_client import HubPort
from trackbench.bench.port import CanPort
from trackbench.bench.twin import TwinNode
from trackbench.bench.twin_faults import Fault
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


def _start_hub(host: str, port: int) -> tuple[subprocess.Popen[str], int]:
    """`trackbench hub` as its own process (not a thread: it would share the twin's GIL)."""
    hub = subprocess.Popen(
        [sys.executable, "-m", "trackbench", "hub", "--host", host, "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    assert hub.stdout is not None
    line = hub.stdout.readline()
    try:
        return hub, int(json.loads(line)["port"])
    except (json.JSONDecodeError, KeyError, TypeError):
        _stop(hub)
        raise BusConfigError(f"hub: could not listen on {host}:{port}") from None


def _stop(hub: subprocess.Popen[str] | None) -> None:
    if hub is None:
        return
    hub.terminate()
    try:
        hub.wait(5)
    except subprocess.TimeoutExpired:
        hub.kill()
        hub.wait()


def _close(port: CanPort | HubPort) -> None:
    if isinstance(port, CanPort):
        port.bus.shutdown()
    else:
        port.close()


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
    hub = None
    try:
        if args.bus:
            config = BusConfig.parse(args.bus)
            port: CanPort | HubPort = CanPort(open_bus(config))
        else:
            hub, hub_port = _start_hub(args.host, args.port)
            config = BusConfig.hub(hub_port, args.host)
            port = HubPort(args.host, hub_port, config.opened_channel())
    except BenchError as exc:
        _stop(hub)
        raise UsageError(str(exc)) from None
    print(json.dumps({"twin": "ready", "bus": config.describe()}), flush=True)
    node = TwinNode(port, TwinModel(params), faults, lockstep=args.clock == "lockstep")
    try:
        if args.duration_s:
            node.run_for(args.duration_s, stop.is_set)
        else:
            node.run_until(stop.is_set)
    finally:
        _close(port)
        _stop(hub)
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
