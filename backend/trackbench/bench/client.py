"""The worker's end of the bench link: the latest value of every signal, frame ages, counts.

`poll()` drains what has arrived without blocking (a listener only enqueues, the loop drains)
and keeps the newest value per signal and the arrival time per frame; frames the protocol
rejects are counted by kind by the port, never raised. `send()` fills the frame's alive counter;
the port counts the bits, so the measured bus load is the traffic this node saw and sent.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Mapping

from trackbench.bench.port import Port
from trackbench.bench.protocol import Decoded


class BenchClient:
    """Latest signal values and frame arrival times from one port (a bus, or a wire)."""

    def __init__(self, port: Port) -> None:
        self.port = port
        self.protocol = self.port.protocol
        self.latest: dict[str, float] = {}
        self.seen: dict[str, float] = {}
        self.received: collections.Counter[str] = collections.Counter()
        self._counters: collections.Counter[str] = collections.Counter()
        self._alive = {
            m.name: self.protocol.alive_counter(m.name) for m in self.protocol.database.messages
        }
        self._started = time.perf_counter()

    @property
    def rejected(self) -> collections.Counter[str]:
        return self.port.rejected

    def poll(self, now: float | None = None) -> int:
        """Take in every frame that has arrived; returns how many."""
        now = time.perf_counter() if now is None else now
        count = 0
        while (frame := self.port.recv(0.0)) is not None:
            self.take(frame, now)
            count += 1
        return count

    def take(self, frame: Decoded, now: float) -> None:
        """One received frame: its values become the latest, `now` its arrival."""
        self.latest.update(frame.signals)
        self.seen[frame.name] = now
        self.received[frame.name] += 1

    def age(self, name: str, now: float) -> float:
        """Seconds since frame `name` last arrived (inf if never)."""
        seen = self.seen.get(name)
        return float("inf") if seen is None else now - seen

    def send(self, name: str, values: Mapping[str, float]) -> int | None:
        """Send frame `name`, its alive counter filled in; returns that counter (None: none)."""
        counter = self._alive[name]
        if counter is None:
            self.port.send(name, values)
            return None
        self._counters[name] += 1
        value = self._counters[name] % counter[1]
        self.port.send(name, {**values, counter[0]: value})
        return value

    def load(self, bitrate: int, elapsed_s: float | None = None) -> tuple[float, float]:
        """(measured bus load as a fraction of `bitrate`, frames per second) over `elapsed_s`
        (default: the wall time since the start; a lockstep run gives its simulated time, the
        load its traffic would put on a bus at the bench's rate)."""
        if elapsed_s is None:
            elapsed_s = time.perf_counter() - self._started
        elapsed = max(elapsed_s, 1e-9)
        frames, bits = self.port.traffic()
        return bits / elapsed / bitrate, frames / elapsed
