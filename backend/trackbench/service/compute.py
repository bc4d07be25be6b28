"""The service's CPU-heavy work, in a low-priority process of its own: the current stop's E while
it brakes, each stop's analysis at a run's end, a plan's step estimates at its creation.

In the service's process each would hold the interpreter lock for long: an 8 s stop's E costs
≈ 0.2 s of CPU (the Hampel filter's window medians), a 300-step plan's estimates ≈ 0.5 s; the
live stream and, worse, an e-stop request would wait for it (measured: a bench e-stop's p99
went from 23 to 180 ms while four clients created such plans). The pool is made by the service
and handed to the follower and the API; a test may hand in any executor.
"""

from __future__ import annotations

import dataclasses
import multiprocessing as mp
import os
import threading
import time
from concurrent.futures import Executor, Future, ProcessPoolExecutor

import numpy as np

from trackbench.analysis.reference import reference_of
from trackbench.analysis.stops import analyse_run, compare_stop
from trackbench.contracts.channels import COLUMN
from trackbench.contracts.plans import Plan, Step, StopWindow
from trackbench.service.progress import step_estimates_s
from trackbench.worker.settings import LoopSettings

LIVE_E_EVERY_S = 1.0  # the current stop's E is recomputed this often
ANALYSIS_NICENESS = 10  # the live E waits for spare CPU: the service and the bench come first
MIN_ROWS = 128  # fewer samples of a stop give no E yet


def stop_error(settings: LoopSettings, step: Step, rows: np.ndarray) -> dict[str, float | None]:
    """E_max so far of a stop whose samples (those with the load simulation running) are `rows`."""
    if len(rows) < MIN_ROWS:
        return {}
    speeds = rows[0, [COLUMN["speed_rpm_left"], COLUMN["speed_rpm_right"]]]
    reference = reference_of(rows, step, float(speeds.mean()), settings)
    return compare_stop(rows, reference, settings, settings.period_s).e_max


def stop_results(
    settings: LoopSettings, window: StopWindow, rows: np.ndarray, lag_s: float
) -> list[dict[str, object]]:
    """A finished stop's Table 3 row, its samples `rows` alone (the window's own)."""
    alone = dataclasses.replace(window, first_sample=0, last_sample=len(rows))
    return [r.as_json() for r in analyse_run(rows, [alone], settings, lag_s=lag_s)]


def plan_estimates(plan: Plan, settings: LoopSettings) -> list[float]:
    """The plan's expected step durations (s), in plan order."""
    return step_estimates_s(plan, settings.vehicle, settings.brakes, settings.bench, settings.axle)


def analysis_process() -> None:
    """The live-E process: low priority, and gone when the service dies (a killed parent closes
    nothing that would wake a pool worker)."""
    os.nice(ANALYSIS_NICENESS)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(0)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


class ComputePool:
    """One low-priority process, started (its imports done) before the first request needs it."""

    def __init__(self, executor: Executor | None = None) -> None:
        self._executor = executor or ProcessPoolExecutor(
            1, mp_context=mp.get_context("spawn"), initializer=analysis_process
        )
        self._executor.submit(int)  # a pool's process starts on its first submission

    def stop_error(
        self, settings: LoopSettings, step: Step, rows: np.ndarray
    ) -> Future[dict[str, float | None]]:
        return self._executor.submit(stop_error, settings, step, rows)

    def stop_results(
        self, settings: LoopSettings, window: StopWindow, rows: np.ndarray, lag_s: float
    ) -> list[dict[str, object]]:
        return self._executor.submit(stop_results, settings, window, rows, lag_s).result()

    def estimates(self, plan: Plan, settings: LoopSettings) -> list[float]:
        return self._executor.submit(plan_estimates, plan, settings).result()

    def shutdown(self) -> None:
        self._executor.shutdown(cancel_futures=True)
