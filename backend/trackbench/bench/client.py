"""The worker's end of the bench link: the latest value of every signal, frame ages, counts.

`poll()` drains what has arrived without blocking (a listener only enqueues, the loop drains),
decodes it with the DBC and keeps the newest value per signal and the arrival time per frame;
frames the protocol rejects are counted by kind, never raised. `send()` fills the frame's alive
counter and counts the bits, so the measured bus load is the traffic this node saw and sent.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Mapping

import can

from trackbench.bench.errors import BenchError, ProtocolError
from trackbench.bench.protocol import Protocol, frame_bits


class BenchClient:
    """Latest signal values and frame arrival times from one bus."""

    def __init__(self, bus: can.BusABC, protocol: Protocol | None = None) -> None:
        self.bus = bus
        self.protocol = protocol or Protocol()
        self.latest: dict[str, float] = {}
        self.seen: dict[str, float] = {}
        self.received: collections.Counter[str] = collections.Counter()
        self.rejected: collections.Counter[str] = collections.Counter()
        self.bits = 0
        self.frames = 0
        self._counters: collections.Counter[str] = collections.Counter()
        self._started = time.perf_counter()

    def poll(self, now: float | None = None) -> int:
        """Take in every frame that has arrived; returns how many."""
        now = time.perf_counter() if now is None else now
        count = 0
        while (msg := self._recv()) is not None:
            count += 1
            self.frames += 1
            self.bits += frame_bits(msg.dlc, msg.is_extended_id)
            try:
                frame = self.protocol.decode(msg)
            except ProtocolError as exc:
                self.rejected[exc.kind] += 1
                continue
            self.latest.update(frame.signals)
            self.seen[frame.name] = now
            self.received[frame.name] += 1
        return count

    def _recv(self) -> can.Message | None:
        try:
            return self.bus.recv(0.0)
        except (can.CanError, OSError) as exc:
            raise BenchError(f"the bus failed: {exc}") from exc

    def age(self, name: str, now: float) -> float:
        """Seconds since frame `name` last arrived (inf if never)."""
        seen = self.seen.get(name)
        return float("inf") if seen is None else now - seen

    def send(self, name: str, values: Mapping[str, float]) -> None:
        """Encode and send frame `name`, its alive counter filled in."""
        data = dict(values)
        counter = self.protocol.alive_counter(name)
        if counter:
            self._counters[name] += 1
            data[counter[0]] = self._counters[name] % counter[1]
        msg = self.protocol.encode(name, data)
        try:
            self.bus.send(msg)
        except (can.CanError, OSError) as exc:
            raise BenchError(f"the bus refused {name}: {exc}") from exc
        self.frames += 1
        self.bits += frame_bits(msg.dlc, msg.is_extended_id)

    def load(self, bitrate: int, now: float | None = None) -> tuple[float, float]:
        """(measured bus load as a fraction of `bitrate`, frames per second) since the start."""
        elapsed = max((time.perf_counter() if now is None else now) - self._started, 1e-9)
        return self.bits / elapsed / bitrate, self.frames / elapsed
