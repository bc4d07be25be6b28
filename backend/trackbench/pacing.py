"""Periodic pacing that measures itself: period and latency histograms, deadline misses.

`Pacer.wait()` returns at the start of each period: it sleeps until shortly before the deadline
and spins the rest (time.sleep alone wakes 50–100 µs late on Linux). Deadlines stay on one grid:
a period that starts late is counted as a miss and the next ones follow at once until the loop
has caught up, so that a model stepped once per period keeps the wall clock's time (only beyond
RESYNC_PERIODS behind does the grid restart). Histograms are fixed arrays of 10 µs bins, so
measuring allocates nothing in the loop.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Any

BIN_US = 10
BINS = 2000  # 0–20 ms; later values land in the last bin
RESYNC_PERIODS = 20  # behind by more than this, catching up would only burst: restart the grid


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


@dataclass(frozen=True)
class PacingReport:
    """What the pacer measured: period percentiles, |period − nominal| p99, misses."""

    periods: int
    period_p50_us: float
    period_p99_us: float
    period_error_p99_us: float
    latency_p99_us: float
    deadline_misses: int


def pacing_json(report: PacingReport | None, periods: int | None = None) -> dict[str, Any]:
    """The loop figures of a run's JSON; None for an unpaced run (a dry run) but its periods."""
    names = ("period_p50_us", "period_p99_us", "period_error_p99_us", "deadline_misses")
    figures: dict[str, Any] = {name: getattr(report, name, None) for name in names}
    figures["periods"] = report.periods if report is not None else periods
    return figures


class Pacer:
    """Wake every `period_s`; `spin_s` before each deadline is spent spinning, not sleeping."""

    def __init__(self, period_s: float, spin_s: float = 0.0002) -> None:
        self.period_s = period_s
        self.spin_s = spin_s
        self.period = Histogram()
        self.error = Histogram()  # |actual period − nominal|
        self.latency = Histogram()  # wake-up time after the deadline
        self.misses = 0
        self.resyncs = 0
        self._deadline = 0.0
        self._last = 0.0

    def start(self) -> None:
        self._last = time.perf_counter()
        self._deadline = self._last + self.period_s

    def wait(self) -> float:
        """Block until the next period begins; returns its start time (perf_counter seconds)."""
        deadline = self._deadline
        remaining = deadline - time.perf_counter()
        if remaining > self.spin_s:
            time.sleep(remaining - self.spin_s)
        now = time.perf_counter()
        while now < deadline:
            now = time.perf_counter()
        late = now - deadline
        self.latency.add(late)
        actual = now - self._last
        self.period.add(actual)
        self.error.add(abs(actual - self.period_s))
        self._last = now
        if late > self.period_s:  # this period began after the next one was due
            self.misses += 1
        if late > RESYNC_PERIODS * self.period_s:
            self.resyncs += 1
            self._deadline = now + self.period_s
        else:
            self._deadline = deadline + self.period_s
        return now

    def report(self) -> PacingReport:
        return PacingReport(
            periods=self.period.total,
            period_p50_us=self.period.percentile_us(0.5),
            period_p99_us=self.period.percentile_us(0.99),
            period_error_p99_us=self.error.percentile_us(0.99),
            latency_p99_us=self.latency.percentile_us(0.99),
            deadline_misses=self.misses,
        )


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
