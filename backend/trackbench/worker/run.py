"""Running a plan: paced against a bench over CAN in its own process, or as a dry run.

`dry_run` steps the loop against the twin's model in this process as fast as the CPU allows.
`start_bench_run` starts the worker as its own OS process (multiprocessing, spawn): it opens the
configured bus, paces the loop, and hands every chunk of samples, every event and the final
summary to the parent through a queue. Garbage collection is frozen and disabled for the loop and
runs again between runs.
"""

from __future__ import annotations

import gc
import multiprocessing as mp
import queue
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from trackbench.bench.bus import BusConfig, open_bus
from trackbench.bench.client import BenchClient
from trackbench.bench.errors import BenchError
from trackbench.bench.protocol import CLASSIC_CAN_BITRATE
from trackbench.bench.twin_model import Axle, TwinModel, TwinParameters
from trackbench.pacing import Pacer, PacingReport, prefer_realtime
from trackbench.worker.link import CanLink, DirectLink, Link
from trackbench.worker.loop import BenchLoop, Event, LoopSettings, StopWindow
from trackbench.worker.plan import Plan
from trackbench.worker.recorder import CHANNELS, Chunk, Recorder

SPIN_S = 0.0002  # the pacer spins the last 200 µs of each period (sleep alone wakes late)
WORKER_PRIORITY = 20  # SCHED_FIFO, above the twin's: the loop's deadline matters most


@dataclass
class RunResult:
    """A finished run: outcome, events, the stops' sample windows, every sample, the figures."""

    outcome: str
    events: list[Event]
    stops: list[StopWindow]
    data: np.ndarray
    pacing: PacingReport | None = None
    bus_load: float | None = None
    frames_per_s: float | None = None
    rejected: dict[str, int] = field(default_factory=dict)
    wall_s: float = 0.0

    @property
    def duration_s(self) -> float:
        return float(self.data[-1, 0]) if len(self.data) else 0.0


def _loop_budget_s(plan: Plan) -> float:
    """No run outlives the sum of its steps' timeouts plus a minute for the safe state."""
    return sum(step.timeout_s for step in plan.steps) + 60.0


def execute(
    plan: Plan, link: Link, settings: LoopSettings, sink: Any, *, paced: bool
) -> tuple[BenchLoop, PacingReport | None]:
    """Run the loop to its end (always through the safe state); chunks go to `sink`."""
    recorder = Recorder(sink)
    loop = BenchLoop(plan, link, recorder, settings)
    budget = _loop_budget_s(plan)
    # SIGTERM / Ctrl-C are an operator's e-stop: the loop ends through its safe state
    previous = _on_signals(lambda *_: loop.estop())
    gc.collect()
    gc.freeze()
    gc.disable()
    pacer = Pacer(settings.period_s, SPIN_S) if paced else None
    try:
        if pacer is not None:
            pacer.start()
            start = time.perf_counter()
            while not loop.done:
                now = pacer.wait()
                if now - start > budget:
                    loop.estop()
                loop.period(now)
        else:
            t = 0.0
            while not loop.done:
                if t > budget:
                    loop.estop()
                loop.period(t)
                t += settings.period_s
    finally:
        recorder.flush()
        gc.enable()
        gc.unfreeze()
        _on_signals(previous)
    return loop, (pacer.report() if pacer else None)


_SIGNALS = (signal.SIGTERM, signal.SIGINT)


def _on_signals(handlers: Any) -> dict[int, Any]:
    """Install `handlers` (one callable, or {signal: handler}) for SIGTERM and SIGINT in the
    main thread; returns the handlers they replace, to put back."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {signum: signal.getsignal(signum) for signum in _SIGNALS}
    for signum in _SIGNALS:
        handler = handlers.get(signum) if isinstance(handlers, dict) else handlers
        if handler is not None:
            signal.signal(signum, handler)
    return previous


def dry_run(plan: Plan, settings: LoopSettings | None = None, seed: int = 0) -> RunResult:
    """The plan against the twin's model in this process, unpaced."""
    settings = settings or LoopSettings()
    model = TwinModel(TwinParameters(axle=Axle(mode=settings.axle), seed=seed))
    chunks: list[Chunk] = []
    started = time.perf_counter()
    loop, _ = execute(
        plan, DirectLink(model), settings, lambda c: chunks.append(c.copy()), paced=False
    )
    return RunResult(
        outcome=loop.outcome or "aborted",
        events=loop.events,
        stops=loop.stops,
        data=_stack(chunks),
        wall_s=time.perf_counter() - started,
    )


def _stack(chunks: list[Chunk]) -> np.ndarray:
    return np.concatenate(chunks) if chunks else np.empty((0, len(CHANNELS)))


def _worker_main(plan: Plan, settings: LoopSettings, config: BusConfig, out: Any) -> None:
    """The worker process: open the bus, run the paced loop, report through `out`."""
    prefer_realtime(WORKER_PRIORITY)
    try:
        bus = open_bus(config)
    except BenchError as exc:
        out.put(("error", str(exc)))
        return
    try:
        client = BenchClient(bus)
        link = CanLink(client, settings.period_s)
        try:
            link.wait_for_bench()
        except BenchError as exc:
            out.put(("error", str(exc)))
            return
        loop, pacing = execute(
            plan,
            link,
            settings,
            lambda c: out.put(("chunk", c.copy())),
            paced=True,
        )
        load, fps = client.load(config.bitrate or CLASSIC_CAN_BITRATE)
        out.put(
            (
                "done",
                {
                    "outcome": loop.outcome or "aborted",
                    "events": loop.events,
                    "stops": loop.stops,
                    "pacing": pacing,
                    "bus_load": load,
                    "frames_per_s": fps,
                    "rejected": dict(client.rejected),
                },
            )
        )
    finally:
        bus.shutdown()


class BenchRun:
    """A worker process running a plan; `collect()` waits for it and returns the RunResult."""

    def __init__(self, plan: Plan, settings: LoopSettings, config: BusConfig) -> None:
        context = mp.get_context("spawn")
        self._queue = context.Queue()
        self.process = context.Process(
            target=_worker_main,
            args=(plan, settings, config, self._queue),
            name="trackbench-worker",
        )
        self._budget = _loop_budget_s(plan) + 30.0
        self._started = time.perf_counter()
        self.process.start()

    def collect(self) -> RunResult:
        chunks: list[Chunk] = []
        deadline = time.monotonic() + self._budget
        try:
            while True:
                try:
                    kind, payload = self._queue.get(timeout=1.0)
                except queue.Empty:
                    if not self.process.is_alive():
                        raise BenchError("the worker process died without a result") from None
                    if time.monotonic() > deadline:
                        raise BenchError("the worker process did not finish in time") from None
                    continue
                if kind == "chunk":
                    chunks.append(payload)
                elif kind == "error":
                    raise BenchError(payload)
                else:
                    return RunResult(
                        data=_stack(chunks), wall_s=time.perf_counter() - self._started, **payload
                    )
        finally:
            self.process.join(10.0)
            if self.process.is_alive():
                self.process.kill()
                self.process.join()
            self._queue.close()
