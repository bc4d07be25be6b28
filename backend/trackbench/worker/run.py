"""Running a plan: over CAN in its own process on either clock, or as a dry run.

`dry_run` runs the loop in this process against the twin on an in-process wire, unpaced: the
same frames and the same arithmetic as a lockstep run over CAN, as fast as the CPU allows.
`BenchRun` starts the worker as its own OS process (multiprocessing, spawn): it opens the
configured bus (or, for a dry run in the service, the wire), paces the loop on the run's clock,
and hands every chunk of samples with the events since the last one, then the final summary, to
the parent through a queue; the parent's orders (e-stop, abort, hold, resume) come back through
a pipe.
Garbage collection is frozen and disabled for the loop and runs again between runs.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue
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
from trackbench.contracts.messages import (
    ChunkMessage,
    Failed,
    Finished,
    RunSummary,
    Started,
    WorkerMessage,
)
from trackbench.contracts.plans import Plan
from trackbench.pacing import PacingReport, scheduling_for
from trackbench.worker.execute import CHUNK_SAMPLES, execute, pacer_for, worker_deadline_s
from trackbench.worker.link import CanLink, Link, LockstepLink, in_process_bench
from trackbench.worker.loop import BenchLoop
from trackbench.worker.settings import LoopSettings

WORKER_PRIORITY = 20  # SCHED_FIFO, above the twin's: the loop's deadline matters most
# the safe state's own bound (SAFE_STATE_MAX_S, 30 s) and the worker's way out of it
SAFE_STOP_WAIT_S = 40.0
# issue 12: a worker whose loop runs sends a chunk at least every 40 ms of wall time (CHUNK_AGE_S);
# silent for this long, it is hung, and the bench is e-stopped without it
HUNG_S = 0.5
OnChunk = Callable[[np.ndarray], None] | None


@dataclass
class RunResult(RunSummary):
    """A finished run: its summary with every sample, and the wall time it took."""

    data: np.ndarray = field(default_factory=lambda: np.empty((0, len(CHANNELS))))
    wall_s: float = 0.0

    @property
    def duration_s(self) -> float:
        return float(self.data[-1, 0]) if len(self.data) else 0.0


def dry_run(
    plan: Plan, settings: LoopSettings | None = None, on_chunk: OnChunk = None
) -> RunResult:
    """The plan against the twin on an in-process wire in this process, unpaced, with the
    settings' noise seed: the numbers of a lockstep run over CAN. `on_chunk(rows)` sees each
    chunk as it is made (a terminal's progress)."""
    settings = settings or LoopSettings()
    chunks: list[Chunk] = []
    started = time.perf_counter()
    link, _ = in_process_bench(
        settings.period_s, settings.seed, _twin_model(settings), settings.twin
    )

    def keep(chunk: Chunk, _: BenchLoop) -> None:
        chunks.append(chunk.copy())
        if on_chunk is not None:
            on_chunk(chunks[-1])

    loop, _ = execute(plan, link, settings, keep, pacer=None)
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
    scheduling = scheduling_for(settings.clock, WORKER_PRIORITY)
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
    at its next period, `hold()` / `resume()` pause and repeat its step (worker/hold.py);
    `stop_safely()` e-stops it and waits for its safe state's end before anything is killed.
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
        self._budget = worker_deadline_s(plan)
        self.started = time.perf_counter()
        self.process.start()
        child_control.close()
        self._deadline = time.monotonic() + self._budget

    def estop(self) -> None:
        self.order("estop")

    def abort(self) -> None:
        self.order("abort")

    def hold(self) -> None:
        self.order("hold")

    def resume(self) -> None:
        self.order("resume")

    def service_lost(self) -> None:
        """The safe state a dead parent would get: ordered by a bench agent whose service is
        gone while the agent itself lives on."""
        self.order("service_lost")

    def order(self, order: str) -> None:
        """An order for the loop, taken before its next period (execute.py `_order_taker`:
        an unknown one is an e-stop there)."""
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

    def collect(self, on_chunk: OnChunk = None) -> RunResult:
        """Every message until the run's end, as one result; `on_chunk(rows)` as dry_run's."""
        chunks: list[Chunk] = []
        try:
            while True:
                message = self.next()
                if isinstance(message, ChunkMessage):
                    chunks.append(message.rows)
                    if on_chunk is not None:
                        on_chunk(message.rows)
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
