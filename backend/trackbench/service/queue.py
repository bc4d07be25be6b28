"""The run queue's rules, pure: which benches are interchangeable, who may move an entry where,
and when each entry should start (service/scheduler.py applies them to the store).

One queue serves the lab: an entry waits for its run's bench or for any bench of the run's kind.
Order matters only among entries that want the same bench: an entry never starts on a bench an
earlier entry waits for, and an entry for an idle bench does not wait behind one for a busy bench.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass


def bench_kind(axle: str, twin: bool) -> str:
    """Benches a queued run may start on interchangeably: the same axle layout (the run's loop
    settings and step estimates are made for it) and both twins or both hardware (only a twin
    runs on the lockstep clock or takes a twin's truth: run_requests.py)."""
    return f"{axle}/{'twin' if twin else 'hardware'}"


@dataclass(frozen=True)
class Wanted:
    """What an entry waits for: its bench, or (bench None) any bench of `kind`; and how long
    its run should take (the sum of its step estimates)."""

    bench_id: int | None
    kind: str
    duration_s: float


@dataclass(frozen=True)
class Lane:
    """A bench as the estimate sees it: free in `free_in_s` (0 when idle), or None when it can
    start nothing until an operator acts (its e-stop latched, no link)."""

    bench_id: int
    kind: str
    free_in_s: float | None


def fits(wanted: Wanted, bench_id: int, kind: str) -> bool:
    return bench_id == wanted.bench_id if wanted.bench_id is not None else kind == wanted.kind


def estimated_starts(
    entries: Sequence[Wanted], lanes: Sequence[Lane]
) -> list[tuple[float | None, int | None]]:
    """(seconds from now, bench) at which each entry, in queue order, should start: each takes
    the fitting bench free first (the lowest id on a tie) and holds it for its duration; (None,
    None) when no fitting bench can start anything. The estimate adds no time between runs."""
    free = {lane.bench_id: lane.free_in_s for lane in lanes}
    kinds = {lane.bench_id: lane.kind for lane in lanes}
    starts: list[tuple[float | None, int | None]] = []
    for wanted in entries:
        open_ = [(at, b) for b, at in free.items() if at is not None and fits(wanted, b, kinds[b])]
        if not open_:
            starts.append((None, None))
            continue
        start, bench = min(open_)
        free[bench] = start + wanted.duration_s
        starts.append((start, bench))
    return starts


class MoveError(Exception):
    """A technician's move that would pass someone else's entry: the sentence says whose."""


def reordered(
    order: Sequence[tuple[int, str]], entry_id: int, position: int, owns: Callable[[str], bool]
) -> list[int]:
    """The queue's entry ids after moving `entry_id` to `position` (1 = the head, clipped to
    the queue's length). `order` is (entry id, owner) in queue order. An entry moves only past
    entries its mover owns (`owns(owner)`: the same person, or an admin, who owns them all):
    a technician reorders their own runs and never jumps anyone else's."""
    ids = [entry for entry, _ in order]
    start = ids.index(entry_id)
    end = min(max(position, 1), len(ids)) - 1
    low, high = sorted((start, end))
    passed = [(entry, owner) for entry, owner in order[low : high + 1] if entry != entry_id]
    other = next(((entry, owner) for entry, owner in passed if not owns(owner)), None)
    if other is not None:
        raise MoveError(
            f"entry {other[0]} between is {other[1]}'s: you may move your entries past your "
            "own only (an admin may move any)"
        )
    ids.insert(end, ids.pop(start))
    return ids
