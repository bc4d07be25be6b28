"""The twin with its hub in one process, on one event loop: the bench and its bus together.

A lockstep period over CAN was worker → hub → twin → hub → worker: three processes woken on a
2-core machine, the twin's frames formatted and parsed twice. With the twin on its hub's event
loop it is worker → twin → worker, two processes (docs/bench.md, "Transport between processes":
stop 1 in lockstep at max pace 3.16× real time against 1.81×).

The twin is the hub's local node (`LocalPort`): what the hub's clients send reaches it decoded,
with no socket between, and its own frames go to every client in one write a period. In lockstep
it steps inside the callback that received the worker's MOTOR_CMD. On its own clock (realtime)
it keeps its paced loop, and the event loop runs while it waits for its next period: the hub
relays at once between the twin's periods, and waits during one (≈ 0.1 ms on a quiet host).
"""

from __future__ import annotations

import asyncio
import collections
from collections.abc import Callable, Mapping

from trackbench.bench.errors import ProtocolError
from trackbench.bench.hub import Frame, Hub
from trackbench.bench.protocol import Decoded, Protocol, frame_bits
from trackbench.bench.twin import LOCKSTEP_POLL_S, TwinNode


class LocalPort:
    """The twin's port on its hub: frames from the hub's clients in, its own out at `flush()`."""

    def __init__(self, hub: Hub, protocol: Protocol | None = None) -> None:
        self.hub = hub
        self.protocol = protocol or Protocol()
        self.rejected: collections.Counter[str] = collections.Counter()
        self.frames = self.bits = 0
        self.arrived: Callable[[], None] = lambda: None  # after each delivery
        self._inbox: collections.deque[Decoded] = collections.deque()
        self._held: list[Frame] = []
        hub.attach(self)

    def deliver(self, frames: list[Frame], stamp: float) -> None:
        """Frames (id in hex, data) another client sent, arrived at `stamp` (time.time())."""
        for can_id, data in frames:
            extended = len(can_id) != 3
            self.frames += 1
            self.bits += frame_bits(len(data), extended)
            try:
                self._inbox.append(
                    self.protocol.decode_frame(int(can_id, 16), data, stamp, extended)
                )
            except ProtocolError as exc:
                self.rejected[exc.kind] += 1
        self.arrived()

    def send(self, name: str, values: Mapping[str, float], saturate: bool = False) -> None:
        """Frame `name` held for the next flush: its codec's bytes, no python-can message."""
        codec = self.protocol.codec(name)
        self._held.append((b"%03X" % codec.frame_id, codec.encode(values, saturate)))
        self.frames += 1
        self.bits += frame_bits(codec.length)

    def flush(self) -> None:
        """The frames sent since the last flush, to every client in one write each."""
        if self._held:
            self.hub.broadcast(self, self._held)
            self._held = []

    def recv(self, timeout_s: float = 0.0) -> Decoded | None:
        """The next frame delivered; nothing arrives while the caller waits (the loop delivers)."""
        return self._inbox.popleft() if self._inbox else None

    def traffic(self) -> tuple[int, int]:
        return self.frames, self.bits


def run_hosted(
    node: TwinNode, port: LocalPort, loop: asyncio.AbstractEventLoop, stop: Callable[[], bool]
) -> None:
    """The twin's periods until `stop()`. Paced, the event loop runs while the twin waits for
    its next period, and once more after it (a late period does not wait); in lockstep the
    loop runs until the twin leaves it, each MOTOR_CMD stepping the twin as it arrives."""
    port.arrived = lambda: _take_lockstep(node, port, loop)
    with node.own_process():
        while not stop():
            if node.lockstep:
                _serve_lockstep(node, port, loop, stop)
            else:
                now = node.pacer.wait(lambda seconds: _run_for(loop, seconds))
                _run_once(loop)  # what came since the loop stopped; all of it if it did not wait
                node.step(now)
                port.flush()
                _take_lockstep(node, port, loop)  # what came with a switch into lockstep


def _take_lockstep(node: TwinNode, port: LocalPort, loop: asyncio.AbstractEventLoop) -> None:
    """In lockstep every frame is taken as it comes and its answer goes at once; on the wall
    clock they wait in the inbox for the next period."""
    stepping = node.lockstep
    while node.lockstep and (frame := port.recv()) is not None:
        node.take(frame)
    port.flush()
    if stepping and not node.lockstep:
        loop.stop()  # back to the paced periods


def _serve_lockstep(
    node: TwinNode, port: LocalPort, loop: asyncio.AbstractEventLoop, stop: Callable[[], bool]
) -> None:
    """The loop until the twin leaves lockstep (a TWIN_CLOCK, or 1 s without a command) or
    `stop()`; both are looked at every LOCKSTEP_POLL_S."""
    watch_next: list[asyncio.TimerHandle] = []

    def watch() -> None:
        node.check_idle()
        port.flush()
        if stop() or not node.lockstep:
            loop.stop()
        else:
            watch_next[:] = [loop.call_later(LOCKSTEP_POLL_S, watch)]

    watch_next.append(loop.call_later(LOCKSTEP_POLL_S, watch))
    loop.run_forever()
    watch_next[0].cancel()


def _run_for(loop: asyncio.AbstractEventLoop, seconds: float) -> None:
    """The event loop for `seconds`: the hub relays at once while the twin waits for its next
    period (its selector waits to the microsecond: cli/twin.py)."""
    loop.call_later(seconds, loop.stop)
    loop.run_forever()


def _run_once(loop: asyncio.AbstractEventLoop) -> None:
    """One pass of the event loop: the I/O that is ready and its callbacks, no waiting."""
    loop.call_soon(loop.stop)
    loop.run_forever()
