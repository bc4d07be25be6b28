"""The service's own line to a bench for the e-stop and its reset, kept open.

Pressing must never wait for a bus to open: python-can's socketcand client needs a handshake and
the hub's 20 ms raw-mode grace before its first frame. On a socketcand bus (the twin's hub, a
bench reached over the network) the line therefore stays open in socketcand's BCM mode, which
sends and receives nothing (`bench.port.SendPort`); any other interface opens its bus for each
press, having no such mode. A lost connection is opened again once, at once.

A press sends ESTOP_WORKER (command 1) `REPEATS` times: a lost frame must not lose the e-stop.
The bench latches it. A reset withdraws the service's own e-stop command (ESTOP_WORKER 0) and
sends ESTOP_RESET; the bench clears its latch only if nothing else still commands an e-stop.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

from trackbench.bench.bus import BusConfig, open_bus
from trackbench.bench.client import BenchClient
from trackbench.bench.errors import BenchError
from trackbench.bench.port import CanPort, SendPort

REPEATS = 3
CAUSE_OPERATOR = 1  # the DBC's EStopCause "operator"


class EStopLine:
    """`press()` and `reset()` for one bench; each returns "" or why the frames were not sent."""

    def __init__(self, config: BusConfig) -> None:
        self.config = config
        self._lock = threading.Lock()  # held only while frames go out, never across a request
        self._client: BenchClient | None = None

    def press(self) -> str:
        frame: dict[str, float] = {"EStopCommand": 1, "EStopCause": CAUSE_OPERATOR}
        return self._send([("ESTOP_WORKER", frame)] * REPEATS)

    def reset(self) -> str:
        withdraw: dict[str, float] = {"EStopCommand": 0, "EStopCause": 0}
        reset: dict[str, float] = {"EStopReset": 1}
        return self._send([("ESTOP_WORKER", withdraw), ("ESTOP_RESET", reset)])

    def close(self) -> None:
        with self._lock:
            self._drop()

    def _send(self, frames: list[tuple[str, dict[str, float]]]) -> str:
        with self._lock:
            for attempt in (1, 2):  # a line the hub closed meanwhile is opened again, once
                try:
                    with self._connected() as client:
                        for name, values in frames:
                            client.send(name, values)
                    return ""
                except BenchError as exc:
                    self._drop()
                    if attempt == 2:
                        return str(exc)
        return ""

    @contextmanager
    def _connected(self) -> Iterator[BenchClient]:
        if self.config.interface != "socketcand":
            bus = open_bus(self.config)
            try:
                yield BenchClient(CanPort(bus))
            finally:
                bus.shutdown()
            return
        if self._client is None:
            options = self.config.options
            channel = self.config.opened_channel()
            port = SendPort(str(options["host"]), int(options["port"]), channel)
            self._client = BenchClient(port)
        yield self._client

    def _drop(self) -> None:
        if self._client is not None and isinstance(self._client.port, SendPort):
            self._client.port.close()
        self._client = None
