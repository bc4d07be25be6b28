"""Running a plan: over CAN in its own process on either clock, or as a dry run.

`dry_run` runs the loop in this process against the twin on an in-process wire, unpaced: the
same frames and the same arithmetic as a lockstep run over CAN, as fast as the CPU allows.
`BenchRun` starts the worker as its own OS process (multiprocessing, spawn): it opens the
configured bus (or, for a dry run in the service, the wire), paces the loop on the run's clock,
and hands every chunk of samples with the events since the last one, then the final summary, to
the parent through a queue; the parent's e-stop and abort orders come back through a pipe.
Garbage collection is frozen and disabled for the loop and runs again between runs.
"""

from __future__ import annotations

import contextlib
import gc
import multiprocessing as mp
import os
import queue
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any

import numpy as np

from trackbench.bench.bus import BusConfig, open_bus
from trackbench.bench.client import BenchClient
from trackbench.bench.errors import BenchError
from trackbench.bench.port import CanPort
from trackbench.bench.protocol import CLASSIC_CAN_BITRATE
from trackbench.bench.twin_model import Axle, TwinModel, TwinParameters
from trackbench.contracts.channels import CHANNELS, Chunk
from trackbench.contracts.events import StopCause
from trackbench.contracts.messages import (
    ChunkMessage,
    Failed,
    Finished,
    RunSummary,
    Started,
    WorkerMessage,
)
from trackbench.contracts.plans import Plan
from trackbench.pacing import Pacer, PacingReport, StepPacer, prefer_realtime
from trackbench.worker.link import CanLink, Link, LockstepLink, in_process_bench
from trackbench.worker.loop import BenchLoop
from trackbench.worker.recorder import Recorder
from trackbench.worker.settings import LoopSettings

SPIN_S = 0.0002  # the pacer spins the last 200 µs of each period (sleep alone wakes late)
WORKER_PRIORITY = 20  # SCHED_FIFO, above the twin's: the loop's deadline matters most
CHUNK_SAMPLES = 40  # 40 ms at 1 kHz: live frames at 25 Hz, a sample ≤ 40 ms old when sent
CHUNK_AGE_S = 0.04  # and a paced run's chunk goes once this old, however few periods it holds
# the safe state's own bound (SAFE_STATE_MAX_S, 30 s) and the worker's way out of it
SAFE_STOP_WAIT_S = 40.0
# issue 12: a worker whose loop runs sends a chunk at least every 40 ms of wall time (CHUNK_AGE_S);
# silent for this long, it is hung, and the bench is e-stopped without it
HUNG_S = 0.5


@dataclass
class RunResult(RunSummary):
    """A finished run: its summary with every sample, and the wall time it took."""

    data: np.ndarray = field(default_factory=lambda: np.empty((0, len(CHANNELS))))
    wall_s: float = 0.0

    @property
    def duration_s(self) -> float:
        return float(self.data[-1, 0]) if len(self.data) else 0.0


def loop_budget_s(plan: Plan) -> float:
    """No run outlives the sum of its steps' timeouts plus a minute for the safe state."""
    return sum(step.timeout_s for step in plan.steps) + 60.0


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
        while not loop.done:
            wall = pacer.wait() if pacer is not None else 0.0
            now = wall if wall_clock else k * settings.period_s
            if (now - start if wall_clock else now) > budget:
                loop.estop()
            if control is not None:
                _take_orders(control, loop)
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
    """The run's clock: lockstep periods at its pace, or a real bench's deadlines."""
    if settings.clock == "lockstep":
        return StepPacer(settings.period_s, settings.pace, SPIN_S, scheduling)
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


def dry_run(plan: Plan, settings: LoopSettings | None = None) -> RunResult:
    """The plan against the twin on an in-process wire in this process, unpaced, with the
    settings' noise seed: the numbers of a lockstep run over CAN."""
    settings = settings or LoopSettings()
    chunks: list[Chunk] = []
    started = time.perf_counter()
    link, _ = in_process_bench(
        settings.period_s, settings.seed, _twin_model(settings), settings.twin
    )
    loop, _ = execute(plan, link, settings, lambda c, _: chunks.append(c.copy()), pacer=None)
    return RunResult(
        **vars(_summary(loop, None)), data=_stack(chunks), wall_s=time.perf_counter() - started
    )


def _twin_model(settings: LoopSettings) -> TwinModel:
    """The twin of a dry run: the run's nominal bench and brakes; its truth, period and seed
    come over the wire (TWIN_TRUTH, TWIN_CLOCK), as they would to a twin over CAN."""
    return TwinModel(
        TwinParameters(bench=settings.bench, brakes=settings.brakes, axle=Axle(mode=settings.axle))
    )


def _stack(chunks: list[Chunk]) -> np.ndarray:
    return np.concatenate(chunks) if chunks else np.empty((0, len(CHANNELS)))


def _summary(loop: BenchLoop, pacing: PacingReport | None, **figures: Any) -> RunSummary:
    return RunSummary(
        loop.outcome or "aborted",
        loop.events,
        loop.stops,
        pacing,
        link_lag_s=loop.link_lag_s,
        **figures,
    )


def _take_orders(control: Connection, loop: BenchLoop) -> None:
    """The parent's orders (`estop`, `abort`, `service_lost`) that have come; the pipe closing
    means the parent died."""
    try:
        while control.poll():
            order = control.recv()
            if order == "abort":
                loop.abort()
            elif order == "service_lost":  # a bench agent's link to its service (issue 17)
                loop.estop(StopCause.SERVICE_LOST, "the bench agent lost its service")
            else:
                loop.estop()
    except (EOFError, OSError):
        loop.estop(StopCause.SERVICE_LOST, "the service that started this run is gone")


def _streamer(out: Any) -> Callable[[Chunk, BenchLoop], None]:
    """Each chunk goes out with the events that happened since the previous one, and the wall
    clock (UNIX s) of its hand-on, within one period of its newest sample: live latency."""
    sent = 0

    def put(chunk: Chunk, loop: BenchLoop) -> None:
        nonlocal sent
        out.put(ChunkMessage(chunk.copy(), loop.events[sent:], time.time()))
        sent = len(loop.events)

    return put


@dataclass(frozen=True)
class _Job:
    plan: Plan
    settings: LoopSettings
    config: BusConfig | None  # None: a dry run against the twin's model
    chunk_samples: int


def _worker_main(job: _Job, out: Any, control: Connection) -> None:
    """The worker process: open the bus (or the twin's model for a dry run), run the loop,
    stream chunks and events through `out`, then the summary."""
    parent = os.getppid()
    try:
        _work(job, out, control)
    finally:
        if os.getppid() != parent:  # orphaned: nobody reads `out`, do not wait to flush it
            out.cancel_join_thread()


def _work(job: _Job, out: Any, control: Connection) -> None:
    plan, settings, config, chunk_samples = job.plan, job.settings, job.config, job.chunk_samples
    if config is None:
        link: Link = in_process_bench(
            settings.period_s, settings.seed, _twin_model(settings), settings.twin
        )[0]
        loop, pacing = execute(
            plan,
            link,
            settings,
            _streamer(out),
            pacer=None,
            control=control,
            chunk_samples=chunk_samples,
        )
        out.put(Finished(_summary(loop, pacing)))
        return
    # the loop above the service (its live stream included), the hub and the twin
    scheduling = prefer_realtime(WORKER_PRIORITY)
    try:
        bus = open_bus(config)
    except BenchError as exc:
        out.put(Failed(str(exc)))
        return
    try:
        client = BenchClient(CanPort(bus))
        if settings.clock == "lockstep":
            link = LockstepLink(client, settings.period_s, settings.seed, settings.twin)
        else:
            link = CanLink(client, settings.period_s)
        try:
            link.wait_for_bench()
        except BenchError as exc:
            with contextlib.suppress(BenchError):
                link.close()  # a twin restarted into lockstep goes back to its own clock
            out.put(Failed(str(exc)))
            return
        out.put(Started(time.time()))
        loop, pacing = execute(
            plan,
            link,
            settings,
            _streamer(out),
            pacer=pacer_for(settings, scheduling),
            control=control,
            chunk_samples=chunk_samples,
        )
        simulated = loop.recorder.samples * settings.period_s
        load, fps = client.load(
            config.bitrate or CLASSIC_CAN_BITRATE,
            simulated if settings.clock == "lockstep" else None,
        )
        figures = {"bus_load": load, "frames_per_s": fps, "rejected": dict(client.rejected)}
        out.put(Finished(_summary(loop, pacing, **figures)))
    finally:
        bus.shutdown()


def take_until_end(
    next_message: Callable[[float], object], timeout_s: float
) -> list[WorkerMessage]:
    """A stopping worker's messages until its last (Finished or Failed), its death, or
    `timeout_s`; what is no message (None: nothing yet; a bench agent out of reach) is skipped."""
    taken: list[WorkerMessage] = []
    end = time.monotonic() + timeout_s
    with contextlib.suppress(BenchError):
        while time.monotonic() < end:
            message = next_message(0.2)
            if isinstance(message, Started | ChunkMessage | Finished | Failed):
                taken.append(message)
                if isinstance(message, Finished | Failed):
                    break
    return taken


class BenchRun:
    """A worker process running a plan over `config`'s bus on the settings' clock, or (config
    None) a dry run on an in-process wire, unpaced, so that it never shares the caller's GIL.

    `next()` returns the worker's next message (contracts/messages.py); `collect()` waits for
    the end and returns the RunResult. `estop()` / `abort()` order the loop into its safe state
    at its next period; `stop_safely()` e-stops it and waits for its safe state's end before
    anything is killed.
    """

    hung_s = HUNG_S  # silent this long once its loop runs, the worker is hung

    def __init__(
        self,
        plan: Plan,
        settings: LoopSettings,
        config: BusConfig | None,
        chunk_samples: int = CHUNK_SAMPLES,
    ) -> None:
        context = mp.get_context("spawn")
        self._queue = context.Queue()
        self._control, child_control = context.Pipe()
        self.process = context.Process(
            target=_worker_main,
            args=(_Job(plan, settings, config, chunk_samples), self._queue, child_control),
            name="trackbench-worker",
        )
        self._budget = loop_budget_s(plan) + 30.0
        self.started = time.perf_counter()
        self.process.start()
        child_control.close()
        self._deadline = time.monotonic() + self._budget

    def estop(self) -> None:
        self._order("estop")

    def abort(self) -> None:
        self._order("abort")

    def service_lost(self) -> None:
        """The safe state a dead parent would get: ordered by a bench agent whose service is
        gone while the agent itself lives on."""
        self._order("service_lost")

    def _order(self, order: str) -> None:
        with contextlib.suppress(BrokenPipeError, OSError):  # ended already: nothing to stop
            self._control.send(order)

    def next(self, timeout_s: float = 1.0) -> WorkerMessage | None:
        """The worker's next message, None if none came within `timeout_s`; BenchError when the
        worker died without a result or outlived its plan's budget."""
        try:
            message: WorkerMessage = self._queue.get(timeout=timeout_s)
        except queue.Empty:
            if not self.process.is_alive():
                raise BenchError("the worker process died without a result") from None
            if time.monotonic() > self._deadline:
                raise BenchError("the worker process did not finish in time") from None
            return None
        return message

    def collect(self) -> RunResult:
        chunks: list[Chunk] = []
        try:
            while True:
                message = self.next()
                if isinstance(message, ChunkMessage):
                    chunks.append(message.rows)
                elif isinstance(message, Failed):
                    raise BenchError(message.reason)
                elif isinstance(message, Finished):
                    return RunResult(
                        **vars(message.summary),
                        data=_stack(chunks),
                        wall_s=time.perf_counter() - self.started,
                    )
        finally:
            self.close()

    def stop_safely(self, timeout_s: float = SAFE_STOP_WAIT_S) -> list[WorkerMessage]:
        """E-stop the loop and take its messages until it has finished (its safe state ends
        when the spindles rest, 30 s at most) or `timeout_s`; then close. The messages taken."""
        self.estop()
        taken = take_until_end(self.next, timeout_s)
        self.close()
        return taken

    def close(self) -> None:
        """Wait briefly for the worker to exit (kill it if it will not) and free the pipes."""
        self.process.join(10.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self._queue.close()
        self._control.close()
