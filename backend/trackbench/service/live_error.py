"""The current stop's E while it brakes, computed in a low-priority process of its own.

Over an 8 s stop it costs ≈ 0.2 s of CPU (the Hampel filter's window medians), which in the
service's process would hold the interpreter lock and stall the live stream. The pool is made
by the service and handed to each run's follower; a test may hand in any executor.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import threading
import time
from concurrent.futures import Executor, Future, ProcessPoolExecutor

import numpy as np

from trackbench.analysis.reference import reference_stop
from trackbench.analysis.stops import brake_commands, compare_stop
from trackbench.contracts.channels import COLUMN
from trackbench.contracts.plans import Step
from trackbench.worker.loop import LoopSettings

LIVE_E_EVERY_S = 1.0  # the current stop's E is recomputed this often
ANALYSIS_NICENESS = 10  # the live E waits for spare CPU: the service and the bench come first
MIN_ROWS = 128  # fewer samples of a stop give no E yet


def stop_error(settings: LoopSettings, step: Step, rows: np.ndarray) -> dict[str, float | None]:
    """E_max so far of a stop whose samples (those with the load simulation running) are `rows`."""
    if len(rows) < MIN_ROWS:
        return {}
    speeds = rows[0, [COLUMN["speed_rpm_left"], COLUMN["speed_rpm_right"]]]
    commands = brake_commands(rows)
    reference = reference_stop(
        settings, step.road, step.pressure_mpa, float(speeds.mean()), commands
    )
    return compare_stop(rows, 0, len(rows), reference, settings.period_s, settings.axle).e_max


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


class LiveErrorPool:
    """One live-E process, started (its imports done) before the first run needs it."""

    def __init__(self, executor: Executor | None = None) -> None:
        self._executor = executor or ProcessPoolExecutor(
            1, mp_context=mp.get_context("spawn"), initializer=analysis_process
        )
        self._executor.submit(int)  # a pool's process starts on its first submission

    def submit(
        self, settings: LoopSettings, step: Step, rows: np.ndarray
    ) -> Future[dict[str, float | None]]:
        return self._executor.submit(stop_error, settings, step, rows)

    def shutdown(self) -> None:
        self._executor.shutdown(cancel_futures=True)
