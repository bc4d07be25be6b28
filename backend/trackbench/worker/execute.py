"""Running a plan's loop to its end in this process: its clock (a pacer or none), the parent's
orders taken before every period, SIGTERM and Ctrl-C as an operator's e-stop, the run's time
budget, and the recorder's chunks to a sink. worker/run.py runs it in a worker process (or, for a
dry run, here); the garbage collector is frozen and off while the loop runs.
"""

from __future__ import annotations

import contextlib
import gc
import select
import signal
import threading
import time
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

from trackbench.bench.errors import BenchError
from trackbench.contracts.channels import Chunk
from trackbench.contracts.events import StopCause
from trackbench.contracts.plans import Plan
from trackbench.pacing import Pacer, PacingReport, StepPacer
from trackbench.worker.hold import HOLD_MAX_S
from trackbench.worker.link import Link
from trackbench.worker.loop import BenchLoop
from trackbench.worker.recorder import Recorder
from trackbench.worker.settings import LoopSettings

SPIN_S = 0.0002  # the pacer spins the last 200 µs of each period (sleep alone wakes late)
CHUNK_SAMPLES = 40  # 40 ms at 1 kHz: live frames at 25 Hz, a sample ≤ 40 ms old when sent
CHUNK_AGE_S = 0.04  # and a paced run's chunk goes once this old, however few periods it holds


def loop_budget_s(plan: Plan) -> float:
    """No run outlives the sum of its steps' timeouts plus a minute for the safe state, its
    holds not counted."""
    return sum(step.timeout_s for step in plan.steps) + 60.0


def worker_deadline_s(plan: Plan) -> float:
    """How long the service waits for a worker's end: its budget, its holds, and 30 s."""
    return loop_budget_s(plan) + HOLD_MAX_S + 30.0


def execute(
    plan: Plan,
    link: Link,
    settings: LoopSettings,
    sink: Callable[[Chunk, BenchLoop], None],
    *,
    pacer: Pacer | None,
    control: Connection | None = None,
    chunk_samples: int = CHUNK_SAMPLES,
) -> tuple[BenchLoop, PacingReport | None]:
    """Run the loop to its end (always through the safe state); chunks go to `sink` with the
    loop; orders from `control` (a pipe end) are taken before every period (a listening
    thread would wait for the interpreter lock, up to its 5 ms switch interval).

    The loop's time is period k·T unless a realtime `Pacer` gives it the wall clock's: in
    lockstep (a StepPacer) and unpaced (None: the dry run) time is the periods stepped.
    """
    if settings.calibration:
        link.calibrate({name: (gain, offset) for name, gain, offset in settings.calibration})
    age_s = CHUNK_AGE_S if pacer is not None else None  # a dry run: chunks by their size alone
    recorder = Recorder(lambda chunk: sink(chunk, loop), chunk_samples, age_s)
    loop = BenchLoop(plan, link, recorder, settings)
    budget = loop_budget_s(plan)
    wall_clock = pacer is not None and not isinstance(pacer, StepPacer)
    # SIGTERM / Ctrl-C are an operator's e-stop: the loop ends through its safe state
    previous = _on_signals(lambda *_: loop.estop())
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        if pacer is not None:
            pacer.start()
        start, k = time.perf_counter(), 0
        take_orders = _order_taker(control) if control is not None else None
        while not loop.done:
            wall = pacer.wait() if pacer is not None else 0.0
            now = wall if wall_clock else k * settings.period_s
            if (now - start if wall_clock else now) - loop.held_s > budget:
                loop.estop()
            if take_orders is not None:
                take_orders(loop)
            loop.period(now)
            k += 1
    finally:
        recorder.flush()
        with contextlib.suppress(BenchError):  # a failed bus has nothing to hand back
            link.close()
        gc.enable()
        gc.unfreeze()
        _on_signals(previous)
    return loop, (pacer.report() if pacer else None)


def pacer_for(settings: LoopSettings, scheduling: str) -> Pacer:
    """The run's clock: lockstep periods at its pace, or a real bench's deadlines. A lockstep
    period has no deadline to wake for precisely: it sleeps, and spins never (a spin takes the
    core another bench's loop waits for)."""
    if settings.clock == "lockstep":
        return StepPacer(settings.period_s, settings.pace, 0.0, scheduling)
    return Pacer(settings.period_s, SPIN_S, scheduling)


_SIGNALS = (signal.SIGTERM, signal.SIGINT)


def _on_signals(handlers: Any) -> dict[int, Any]:
    """Install `handlers` (one callable, or {signal: handler}) for SIGTERM and SIGINT in the
    main thread; returns the handlers they replace, to put back."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous: dict[int, Any] = {signum: signal.getsignal(signum) for signum in _SIGNALS}
    for signum in _SIGNALS:
        handler = handlers.get(signum) if isinstance(handlers, dict) else handlers
        if handler is not None:
            signal.signal(signum, handler)
    return previous


def _order_taker(control: Connection) -> Callable[[BenchLoop], None]:
    """Take the parent's orders (`estop`, `abort`, `hold`, `resume`, `service_lost`) that have
    come; the pipe closing means the parent died; anything else is an e-stop. The pipe is looked
    at with one poll(2) a period (Connection.poll builds a selector each call: 5.0 against
    1.2 µs, measured)."""
    poller = select.poll()
    poller.register(control.fileno(), select.POLLIN)

    def take(loop: BenchLoop) -> None:
        try:
            while poller.poll(0):  # an order, or POLLHUP: the parent is gone
                order = control.recv()
                if order == "abort":
                    loop.abort()
                elif order == "hold":
                    loop.hold()
                elif order == "resume":
                    loop.resume()
                elif order == "service_lost":  # a bench agent's link to its service (issue 17)
                    loop.estop(StopCause.SERVICE_LOST, "the bench agent lost its service")
                else:
                    loop.estop()
        except (EOFError, OSError):
            loop.estop(StopCause.SERVICE_LOST, "the service that started this run is gone")

    return take
