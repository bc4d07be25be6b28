"""A benchmark figure beside its target, and the timing helpers every suite shares."""

from __future__ import annotations

import contextlib
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Figure:
    """One measured figure. `better` is "lower" or "higher": which side of the target passes."""

    name: str
    value: float
    unit: str
    target: float
    better: str = "lower"
    note: str = ""

    @property
    def ok(self) -> bool:
        return self.value <= self.target if self.better == "lower" else self.value >= self.target

    def line(self) -> str:
        relation = "≤" if self.better == "lower" else "≥"
        verdict = "ok  " if self.ok else "MISS"
        note = f"  ({self.note})" if self.note else ""
        return (
            f"{verdict} {self.name:<52} {self.value:>12.4g} {self.unit:<6}"
            f" target {relation} {self.target:g} {self.unit}{note}"
        )


def median_seconds(fn: Callable[[], object], repeats: int = 7) -> float:
    """Median wall time of `fn` over `repeats` calls (the machines are shared and noisy)."""
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def host_steal_s() -> float | None:
    """CPU time the hypervisor has taken from this machine's vCPUs since boot (the steal column
    of /proc/stat), s; None where there is no such file. A real-time figure measured while the
    host steals is the host's as much as the loop's."""
    try:
        fields = Path("/proc/stat").read_text(encoding="ascii").split("\n", 1)[0].split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


@contextlib.contextmanager
def cpu_hog() -> Iterator[None]:
    """A process that never sleeps beside the figure (issue 11: `python3 -c 'while 1: pass'`),
    stopped afterwards: a 2-core machine with one core taken by something else."""
    hog = subprocess.Popen([sys.executable, "-c", "while 1: pass"])
    try:
        yield
    finally:
        hog.kill()
        hog.wait()
