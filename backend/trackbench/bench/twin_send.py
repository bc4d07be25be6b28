"""The twin's frames out: which are due in each period, an ON_CHANGE frame at once when its
values change, each frame's alive counter, and the faults that act on the wire (drop, delay,
freeze, spike).

What a frame says and when a period's frames go are the node's (bench/twin.py), and so is a
silenced twin, which sends nothing at all; the node's `send` puts a frame on its port.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Callable, Sequence

from trackbench.bench.protocol import Decoded, Protocol
from trackbench.bench.twin_faults import Fault, active_fault, freeze_and_spike

ON_CHANGE = ("BENCH_STATUS", "ESTOP_BENCH")  # cyclic, and at once when a value changes


def bench_frames(protocol: Protocol) -> list[str]:
    """The frames the bench sends, in the order of a period's frames."""
    sent = [m for m in protocol.database.messages if m.senders == ["BENCH"]]
    # the status leads a period's frames: a restarted twin's Lockstep bit before its values
    return sorted((m.name for m in sent), key=lambda name: name != "BENCH_STATUS")


def frame_schedule(
    protocol: Protocol, names: Sequence[str], period_s: float, every_period: frozenset[str]
) -> list[tuple[str, ...]]:
    """Each of `names` at its DBC cycle time, counted in periods of `period_s`; the frames in
    `every_period` are due in every period."""
    every = {name: max(1, round(protocol.cycle_time_s(name) / period_s)) for name in names}
    # the frames due in period k are schedule[k % len(schedule)]
    return [
        tuple(name for name in names if k % every[name] == 0 or name in every_period)
        for k in range(math.lcm(*every.values()))
    ]


class Transmitter:
    """The bench's frames through `send`, with `faults` at `t_s`, the faults' time (after the
    first command, negative before it); `restart()` before the first period and at each switch
    of clock."""

    def __init__(
        self,
        protocol: Protocol,
        faults: tuple[Fault, ...],
        send: Callable[[str, dict[str, float]], None],
    ) -> None:
        self.protocol, self.faults, self._send = protocol, faults, send
        self.answers = frozenset(protocol.lockstep_answers())
        self.names = bench_frames(protocol)
        self._alive = {name: protocol.alive_counter(name) for name in self.names}

    def restart(self, period_s: float, lockstep: bool) -> None:
        """The schedule for `period_s`; counters, frozen signals, delayed frames from zero."""
        # in lockstep the answers to a MOTOR_CMD are due in every period whatever the period
        every_period = self.answers if lockstep else frozenset()
        self._schedule = frame_schedule(self.protocol, self.names, period_s, every_period)
        self._counters: collections.Counter[str] = collections.Counter()
        self._frozen: dict[str, float] = {}
        self._delayed: collections.deque[tuple[float, Decoded]] = collections.deque()
        self._last_sent: dict[str, tuple[object, ...]] = {}  # ON_CHANGE frames: their key

    def due(self, tick: int, everything: bool = False) -> Sequence[str]:
        """The frames due in period `tick`; `everything`: every frame (a restarted bench's
        state)."""
        return self.names if everything else self._schedule[tick % len(self._schedule)]

    def changed(
        self, key: Callable[[str], tuple[object, ...]], due: Sequence[str] = ()
    ) -> tuple[str, ...]:
        """The ON_CHANGE frames whose values changed since sent (`key`: what they depend on),
        and not due anyway."""
        changed = []
        for name in ON_CHANGE:
            now_key = key(name)
            if now_key != self._last_sent.get(name):
                self._last_sent[name] = now_key
                if name not in due:
                    changed.append(name)
        return tuple(changed)

    def emit(
        self, name: str, values: dict[str, float], now: float, t_s: float, echo: int | None
    ) -> None:
        """One frame out, with its faults and its alive counter (`echo`: in lockstep the
        MOTOR_CMD's counter, which the frames that answer it repeat)."""
        if self.faults:
            if active_fault(self.faults, "drop", t_s, name):
                return
            freeze_and_spike(self.faults, values, t_s, self._frozen)
        counter = self._alive[name]
        if counter is not None:
            echo = echo if name in self.answers else None
            if echo is None:
                self._counters[name] += 1
                echo = self._counters[name] % counter[1]
            values[counter[0]] = echo
        delay = active_fault(self.faults, "delay", t_s, name) if self.faults else None
        if delay:
            self._delayed.append((now + delay.value, Decoded(name, values, now)))
        else:
            self._send(name, values)

    def release(self, now: float) -> None:
        """The delayed frames whose time has come."""
        while self._delayed and self._delayed[0][0] <= now:
            frame = self._delayed.popleft()[1]
            self._send(frame.name, frame.signals)
