"""`trackbench run`'s progress on a terminal: stop n of N, the step, bench time elapsed and left.

One line on stderr, redrawn in place at most `DRAW_EVERY_S`, and only where stderr is a terminal
and the output is not `--json`: a pipe or a log file gets the result alone. Time left is the
service's own estimate (service/progress.py), the rest of the step's and every later step's.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TextIO

import numpy as np

from trackbench.contracts.channels import CHANNELS
from trackbench.contracts.plans import Plan
from trackbench.service.progress import remaining_s

STEP_COLUMN = CHANNELS.index("step")
DRAW_EVERY_S = 0.2  # five redraws a second: readable, and nothing a loop on a terminal notices
CLEAR_LINE = "\r\x1b[K"


def clock(seconds: float) -> str:
    """m:ss, as a terminal's progress reads."""
    whole = max(round(seconds), 0)
    return f"{whole // 60}:{whole % 60:02d}"


def progress_line(
    plan: Plan, estimates_s: list[float], step: int, t_s: float, step_started_s: float
) -> str:
    """ "stop 2 of 9 · step 5 of 27 (brake) · 0:41 elapsed, ≈ 2:05 left": the stop is the one
    the step belongs to (a spin-up prepares the next stop's brake, a wait follows the last)."""
    steps = plan.steps
    index = min(max(step, 0), len(steps) - 1)
    stops = sum(s.kind == "brake" for s in steps)
    before = sum(s.kind == "brake" for s in steps[:index])
    stop = min(max(before + (steps[index].kind != "wait"), 1), stops)
    left = remaining_s(estimates_s, index, t_s - step_started_s)
    return (
        f"stop {stop} of {stops} · step {index + 1} of {len(steps)} ({steps[index].kind}) · "
        f"{clock(t_s)} elapsed, ≈ {clock(left)} left"
    )


@dataclass
class Progress:
    """Fed each chunk of samples as the run goes (`chunk`); `done` clears the line."""

    plan: Plan
    estimates_s: list[float]
    stream: TextIO
    _step: int = -1
    _step_started_s: float = 0.0
    _drawn_at: float = field(default=-1e9)

    def chunk(self, rows: np.ndarray) -> None:
        if not len(rows):
            return
        last = int(rows[-1, STEP_COLUMN])
        if last != self._step:  # the step began at its first row (steps only go forward)
            first = int(np.flatnonzero(rows[:, STEP_COLUMN] == last)[0])
            self._step, self._step_started_s = last, float(rows[first, 0])
        now = time.monotonic()
        if now - self._drawn_at >= DRAW_EVERY_S:
            self._drawn_at = now
            line = progress_line(
                self.plan, self.estimates_s, self._step, float(rows[-1, 0]), self._step_started_s
            )
            self.stream.write(CLEAR_LINE + line)
            self.stream.flush()

    def done(self) -> None:
        self.stream.write(CLEAR_LINE)
        self.stream.flush()
