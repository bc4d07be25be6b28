"""Periodic pacing that measures itself: period and latency histograms, misses, stalls.

`Pacer.wait()` returns at the start of each period: it sleeps until shortly before the deadline
and spins the rest (time.sleep alone wakes 50–100 µs late on Linux). Deadlines stay on one grid:
a period that starts late is counted as a miss and the next ones follow at once until the loop
has caught up, so that a model stepped once per period keeps the wall clock's time (only beyond
RESYNC_PERIODS behind does the grid restart). That is the realtime clock, a real bench's.

`StepPacer` paces a lockstep run, where the bench waits for the worker: there is no deadline to
miss. At `realtime` pace it sleeps until the period's time on the wall clock (a live run looks
real); a period that starts more than one period late is a stall (the host did not run the
worker or the twin): counted with its length, and the grid restarts from there instead of
bursting to catch up. At `max` pace it does not sleep. Both pacers count stalls the same way.
Histograms are fixed arrays of 10 µs bins, so measuring allocates nothing in the loop.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

from trackbench.sched_slice import SLICE_MIN_NS, set_slice

BIN_US = 10
BINS = 2000  # 0–20 ms; later values land in the last bin
RESYNC_PERIODS = 20  # behind by more than this, catching up would only burst: restart the grid
Clock = Literal["lockstep", "realtime"]
Pace = Literal["realtime", "max"]


class Histogram:
    """Counts of durations in 10 µs bins."""

    __slots__ = ("counts", "total")

    def __init__(self) -> None:
        self.counts = [0] * BINS
        self.total = 0

    def add(self, seconds: float) -> None:
        k = int(seconds * 1e6) // BIN_US
        self.counts[k if 0 <= k < BINS else (0 if k < 0 else BINS - 1)] += 1
        self.total += 1

    def percentile_us(self, q: float) -> float:
        """The upper edge of the bin holding the q-quantile (0 < q ≤ 1), in µs."""
        if not self.total:
            return 0.0
        rank, seen = q * self.total, 0
        for k, count in enumerate(self.counts):
            seen += count
            if seen >= rank:
                return float((k + 1) * BIN_US)
        return float(BINS * BIN_US)


@dataclass
class Stalls:
    """Periods that began more than one period late: how many, their lateness in all, the
    longest (s). A stall is the host's, not the bench's: in lockstep the bench waited too."""

    count: int = 0
    total_s: float = 0.0
    longest_s: float = 0.0

    def add(self, late_s: float) -> None:
        self.count += 1
        self.total_s += late_s
        self.longest_s = max(self.longest_s, late_s)


@dataclass(frozen=True)
class PacingReport:
    """What the pacer measured: period percentiles, |period − nominal| p99, misses (realtime
    only: None in lockstep, which has no deadlines), stalls."""

    periods: int
    period_p50_us: float
    period_p99_us: float
    period_error_p99_us: float
    latency_p99_us: float
    deadline_misses: int | None
    clock: Clock = "realtime"
    pace: Pace = "realtime"
    stalls: Stalls = field(default_factory=Stalls)
    elapsed_s: float = 0.0  # wall time from the first period's start to the last's
    scheduling: str = "normal"  # what the OS gave the loop: "fifo:20" or "normal"


def pacing_json(report: PacingReport | None, periods: int | None = None) -> dict[str, Any]:
    """The loop figures of a run's JSON; None for an unpaced run (a dry run) but its periods."""
    names = ("period_p50_us", "period_p99_us", "period_error_p99_us", "deadline_misses")
    figures: dict[str, Any] = {name: getattr(report, name, None) for name in names}
    figures["periods"] = report.periods if report is not None else periods
    figures["clock"] = report.clock if report is not None else None
    figures["pace"] = report.pace if report is not None else None
    stalls = report.stalls if report is not None else None
    figures["stalls"] = stalls.count if stalls else None
    figures["stall_s"] = round(stalls.total_s, 6) if stalls else None
    figures["longest_stall_s"] = round(stalls.longest_s, 6) if stalls else None
    figures["elapsed_s"] = round(report.elapsed_s, 3) if report is not None else None
    figures["scheduling"] = report.scheduling if report is not None else None
    return figures


class Pacer:
    """Wake every `period_s`; `spin_s` before each deadline is spent spinning, not sleeping."""

    def __init__(self, period_s: float, spin_s: float = 0.0002, scheduling: str = "normal") -> None:
        self.period_s = period_s
        self.spin_s = spin_s
        self.scheduling = scheduling
        self.period = Histogram()
        self.error = Histogram()  # |actual period − nominal|
        self.latency = Histogram()  # wake-up time after the deadline
        self.misses = 0
        self.resyncs = 0
        self.stalls = Stalls()
        self._deadline = 0.0
        self._last = 0.0
        self._started = 0.0

    def start(self) -> None:
        self._started = self._last = time.perf_counter()
        self._deadline = self._last + self.period_s

    def wait(self, sleep: Callable[[float], None] = time.sleep) -> float:
        """Block until the next period begins; returns its start time (perf_counter seconds).
        `sleep(s)` waits (a twin hosting its hub runs the hub's event loop meanwhile)."""
        deadline = self._deadline
        remaining = deadline - time.perf_counter()
        if remaining > self.spin_s:
            sleep(remaining - self.spin_s)
        now = time.perf_counter()
        while now < deadline:
            now = time.perf_counter()
        late = now - deadline
        self.latency.add(late)
        actual = now - self._last
        self.period.add(actual)
        self.error.add(abs(actual - self.period_s))
        self._last = now
        self._late(now, late)
        return now

    def _late(self, now: float, late: float) -> None:
        """Realtime: a period begun after the next was due is a miss; keep to the grid unless
        far behind."""
        if late > self.period_s:
            self.misses += 1
            self.stalls.add(late)
        if late > RESYNC_PERIODS * self.period_s:
            self.resyncs += 1
            self._deadline = now + self.period_s
        else:
            self._deadline += self.period_s

    def report(self) -> PacingReport:
        return PacingReport(
            periods=self.period.total,
            period_p50_us=self.period.percentile_us(0.5),
            period_p99_us=self.period.percentile_us(0.99),
            period_error_p99_us=self.error.percentile_us(0.99),
            latency_p99_us=self.latency.percentile_us(0.99),
            deadline_misses=self.misses,
            stalls=self.stalls,
            elapsed_s=self._last - self._started,
            scheduling=self.scheduling,
        )


class StepPacer(Pacer):
    """Lockstep pacing: the period's time on the wall clock at `realtime` pace, none at `max`;
    a period more than one period late is a stall and restarts the grid (no catch-up burst)."""

    def __init__(
        self, period_s: float, pace: Pace, spin_s: float = 0.0002, scheduling: str = "normal"
    ) -> None:
        super().__init__(period_s, spin_s, scheduling)
        self.pace = pace

    def wait(self, sleep: Callable[[float], None] = time.sleep) -> float:
        if self.pace == "realtime":
            return super().wait(sleep)
        now = time.perf_counter()
        actual = now - self._last
        self.period.add(actual)
        self._last = now
        if actual > 2 * self.period_s:  # as late as a realtime period one period behind
            self.stalls.add(actual - self.period_s)
        return now

    def _late(self, now: float, late: float) -> None:
        if late > self.period_s:
            self.stalls.add(late)
            self._deadline = now + self.period_s
        else:
            self._deadline += self.period_s

    def report(self) -> PacingReport:
        return dataclasses.replace(
            super().report(), deadline_misses=None, clock="lockstep", pace=self.pace
        )


LOCKSTEP_NICE = -10  # the normal scheduler's weight 9548 against a nice-0 thread's 1024


def scheduling_for(clock: Clock, priority: int) -> str:
    """The scheduler a process of the bench's loop asks for on `clock`: SCHED_FIFO at `priority`
    for a real bench's deadlines; in lockstep, which has no deadline (a late period only pauses
    the twin with the worker), the normal scheduler at `LOCKSTEP_NICE`: ahead of the service's
    work (argon2 logins, reports) by weight, sharing the cores fairly with other benches' loops.
    Four lockstep benches at FIFO on two cores starved one another: the lowest-priority twins
    went unanswered for 1 s, their runs aborted (`make bench` lab: 2 of 4 completed). The
    shortest slice lets the loop, waking, preempt the service at once (sched_slice.py)."""
    if clock == "realtime":
        return prefer_realtime(priority)
    with contextlib.suppress(AttributeError, OSError):
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    try:
        os.setpriority(os.PRIO_PROCESS, 0, LOCKSTEP_NICE)
    except OSError:  # an ordinary user may not raise its priority: nice 0
        granted = "normal"
    else:
        granted = f"nice:{LOCKSTEP_NICE}"
    if set_slice(SLICE_MIN_NS):
        granted += f",slice:{SLICE_MIN_NS // 1000}us"
    return granted


def normal_scheduling() -> None:
    """The normal scheduler at nice 0, whatever the parent gave: the service's own work (live
    streams, reports, logins) must never run ahead of its benches' loops, as a service started
    from a real-time process would (it inherits SCHED_FIFO, and starved its lockstep workers
    until the follower called them hung)."""
    with contextlib.suppress(AttributeError, OSError):
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    with contextlib.suppress(OSError):  # a raised nice of the parent's is kept if need be
        os.setpriority(os.PRIO_PROCESS, 0, 0)
    set_slice(0)  # the kernel's own slice: a loop's short one is inherited and outlives the above


def prefer_realtime(priority: int) -> str:
    """Ask the OS for real-time scheduling (SCHED_FIFO at `priority`) for this process.

    A control loop that sleeps most of its period may run FIFO without starving the machine; as
    an ordinary user this is refused, and the loop keeps the normal scheduler. Returns which.
    """
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError):
        return "normal"
    return f"fifo:{priority}"
