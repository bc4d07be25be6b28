"""The run lifecycle: launch a worker, store what it streams, publish it live, analyse the end.

One thread per running run takes the worker's messages (a chunk of 40 samples with the events
since the last one, then the summary). It appends the samples to the store once a second of them
is collected — one transaction with the events and the progress, so a crash of the API or of the
worker loses at most that last second — and publishes a decimated live frame per chunk. When the
worker ends, the run's stops are analysed (E per channel against the reference vehicle) and the
result, the verdict and the loop and bus figures are stored with the run.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import multiprocessing as mp
import os
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import numpy as np

from trackbench.analysis.decimate import minmax
from trackbench.analysis.reference import reference_stop
from trackbench.analysis.stops import analyse_run, brake_commands, compare_stop
from trackbench.bench.bus import BusConfig
from trackbench.bench.errors import BenchError
from trackbench.loadsim.plant import Bench
from trackbench.pacing import pacing_json
from trackbench.physics.brakes import BrakeSystem
from trackbench.physics.contract import parse_vehicle
from trackbench.service.live import LiveHub
from trackbench.service.monitor import BenchMonitor, Latch
from trackbench.service.progress import remaining_s, step_estimates_s
from trackbench.store.db import Store
from trackbench.store.models import BenchRow, EventRow, Run, VehicleVersion
from trackbench.store.queries import append_chunk
from trackbench.worker.loop import CONTROLLED, LINK_TIMEOUT_S, Event, LoopSettings
from trackbench.worker.plan import Plan, Step, parse_plan
from trackbench.worker.recorder import COLUMN
from trackbench.worker.run import BenchRun
from trackbench.worker.safety import default_limits, with_overrides

log = logging.getLogger(__name__)

STORE_SAMPLES = 1000  # one stored chunk per second at 1 kHz (issue 5: "one array per second")
LIVE_POINTS = 2  # per channel per live frame: the chunk's min and max, in order (decimate.py)
# the current stop's E is recomputed this often, in a process of its own: over a 8 s stop it
# costs ≈ 0.2 s of CPU (the Hampel filter's window medians), which in the service's process
# would hold the interpreter lock and stall the live stream
LIVE_E_EVERY_S = 1.0
#: what the live view plots (issue 6 item 3)
LIVE_CHANNELS = (
    "speed_rpm_left",
    "speed_rpm_right",
    "target_rpm_left",
    "target_rpm_right",
    "brake_torque_nm_left",
    "brake_torque_nm_right",
    "chamber_torque_nm",
    "transfer_torque_nm",
    "radius_m",
    "line_pressure_mpa_left",
    "line_pressure_mpa_right",
)
_LIVE_COLUMNS = [COLUMN[name] for name in LIVE_CHANNELS]


ANALYSIS_NICENESS = 10  # the live E waits for spare CPU: the service and the bench come first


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


def stop_error(settings: LoopSettings, step: Step, rows: np.ndarray) -> dict[str, float | None]:
    """E_max so far of a stop whose samples (those with the load simulation running) are `rows`."""
    if len(rows) < 128:
        return {}
    speeds = rows[0, [COLUMN["speed_rpm_left"], COLUMN["speed_rpm_right"]]]
    commands = brake_commands(rows)
    reference = reference_stop(
        settings, step.road, step.pressure_mpa, float(speeds.mean()), commands
    )
    return compare_stop(rows, 0, len(rows), reference, settings.period_s, settings.axle).e_max


def _estop_cause(summary: dict[str, Any] | None) -> str | None:
    """The e-stop cause a run ended with (its last safe state's, if not a controlled stop)."""
    causes = [e.cause for e in (summary or {}).get("events", []) if e.kind == "safe_state"]
    return causes[-1] if causes and causes[-1] not in CONTROLLED else None


class BusyError(Exception):
    """The bench already runs another run."""


class LatchedError(BusyError):
    """The bench's e-stop is latched: no run until its reset."""


def latched_sentence(name: str, bench_id: int, latch: Latch) -> str:
    return (
        f"bench {name}: its e-stop is latched ({latch.by}, {latch.since:%Y-%m-%d %H:%M:%S} UTC); "
        f"reset it with a reason first: POST /api/v1/benches/{bench_id}/estop/reset"
    )


def brakes_with(blending: dict[str, float]) -> BrakeSystem:
    """The brakes with a run's blending thresholds (ParameterError when they are out of order)."""
    return dataclasses.replace(BrakeSystem(), **blending)


def run_settings(run: Run, bench: BenchRow, vehicle: VehicleVersion) -> LoopSettings:
    """The loop's settings from what the run was created with (all validated at creation)."""
    rig = Bench()
    limits = with_overrides(default_limits(rig), bench.limits) if bench.limits else None
    return LoopSettings(
        vehicle=parse_vehicle(vehicle.parameters),
        bench=rig,
        variant=run.settings.get("variant", "d"),
        axle=bench.axle,  # type: ignore[arg-type]
        period_s=float(run.settings.get("period_s", 0.001)),
        link_timeout_s=float(run.settings.get("link_timeout_s", LINK_TIMEOUT_S)),
        limits=limits,
        brakes=brakes_with(run.settings.get("blending", {})),
        clock=run.settings.get("clock", "realtime"),  # runs made before the clocks: realtime
        pace=run.settings.get("pace", "realtime"),
        seed=int(run.settings.get("seed", 0)),
    )


def _finite_list(values: np.ndarray) -> list[float | None]:
    return [float(v) if math.isfinite(v) else None for v in values]


@dataclass
class Active:
    """A run in progress, as its thread knows it."""

    run_id: int
    bench_id: int | None
    worker: BenchRun
    plan: Plan
    settings: LoopSettings
    estimates: list[float]
    started: float = field(default_factory=time.monotonic)
    step_index: int = -1
    step_started_s: float = 0.0
    t_s: float = 0.0
    samples: int = 0
    pending: list[np.ndarray] = field(default_factory=list)
    blocks: list[np.ndarray] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    unstored: list[Event] = field(default_factory=list)
    seq: int = 0
    stop_rows: list[np.ndarray] | None = None  # the current brake step's samples, in chunks
    live_e: dict[str, float | None] = field(default_factory=dict)
    live_e_at: float = 0.0
    live_e_pending: bool = False

    def progress(self) -> dict[str, Any]:
        n = len(self.plan.steps)
        index = min(self.step_index, n - 1)
        elapsed_in_step = self.t_s - self.step_started_s
        return {
            "step": index + 1,
            "steps": n,
            "step_kind": self.plan.steps[index].kind if index >= 0 else None,
            "elapsed_s": round(self.t_s, 3),
            "remaining_s": round(remaining_s(self.estimates, index, elapsed_in_step), 1),
        }


class RunManager:
    """Launches runs, follows them to their end; one run per bench at a time.

    A live frame's `wall_s` is the UNIX time its newest sample was handed on by the worker: a
    client on the same clock measures the live latency as its receive time minus `wall_s`.
    """

    def __init__(self, store: Store, live: LiveHub, monitors: dict[int, BenchMonitor]) -> None:
        self.store, self.live, self.monitors = store, live, monitors
        self._lock = threading.Lock()
        self._active: dict[int, Active] = {}
        self._threads: dict[int, threading.Thread] = {}
        self._pool: ProcessPoolExecutor | None = None
        self._analysis()

    # -- queries --------------------------------------------------------------------------
    def active(self, run_id: int) -> Active | None:
        return self._active.get(run_id)

    def bench_run(self, bench_id: int) -> int | None:
        """The run that holds the bench, if any."""
        with self._lock:
            return self._holder(bench_id)

    def _holder(self, bench_id: int) -> int | None:
        return next((a.run_id for a in self._active.values() if a.bench_id == bench_id), None)

    # -- control --------------------------------------------------------------------------
    def launch(self, run_id: int) -> None:
        """Start the run's worker; BusyError if its bench holds another run, ValueError if the
        run is not in the "created" state, KeyError if there is no such run."""
        with self.store.session() as s:
            run = s.get(Run, run_id)
            if run is None:
                raise KeyError(run_id)
            if run.status != "created":
                raise ValueError(f"run {run_id} is {run.status}; only a created run can start")
            bench = s.get(BenchRow, run.bench_id)
            vehicle = s.get(VehicleVersion, run.vehicle_id)
            assert bench is not None and vehicle is not None
            dry = run.kind == "dry_run"
            plan = parse_plan(run.plan, run.plan_name)
            settings = run_settings(run, bench, vehicle)
            bench_id = None if dry else bench.id
            with self._lock:
                holder = None if bench_id is None else self._holder(bench_id)
                if holder is not None:
                    raise BusyError(f"bench {bench.name} is running run {holder}; abort it or wait")
                monitor = self.monitors.get(bench.id)
                if not dry and monitor is not None and monitor.latch is not None:
                    raise LatchedError(latched_sentence(bench.name, bench.id, monitor.latch))
                config = (
                    None if dry else (monitor.config if monitor else BusConfig.parse(bench.bus))
                )
                if monitor is not None and not dry:
                    monitor.busy.set()
                worker = BenchRun(plan, settings, config)
                active = Active(
                    run_id,
                    bench_id,
                    worker,
                    plan,
                    settings,
                    step_estimates_s(plan, settings.vehicle, settings.brakes, settings.bench),
                )
                self._active[run_id] = active
            run.status, run.started_at = "running", datetime.now(UTC)
            run.steps_total = len(plan.steps)
        thread = threading.Thread(
            target=self._follow, args=(active,), name=f"run-{run_id}", daemon=True
        )
        self._threads[run_id] = thread
        thread.start()

    def stop(self, run_id: int, order: str, by: str = "the service") -> bool:
        """Order a running run into its safe state (`estop` or `abort`); False if not running.
        An e-stop goes to the worker (a pipe: at once, and its run records the operator as the
        source) and then, should the worker hang, to the bench itself."""
        active = self._active.get(run_id)
        if active is None:
            return False
        if order == "estop":
            active.worker.estop()
            monitor = self.monitors.get(active.bench_id) if active.bench_id else None
            if monitor is not None:
                monitor.press(f"{by}: e-stop of run {run_id}")
        else:
            active.worker.abort()
        return True

    def estop_bench(self, bench_id: int, by: str) -> tuple[int | None, str]:
        """E-stop the bench itself at once, then whatever runs on it; (run id, problem). Takes
        no lock and waits for nothing: a run that ends meanwhile is simply gone."""
        monitor = self.monitors.get(bench_id)
        problem = monitor.press(f"{by}: bench e-stop") if monitor else "the bench has no bus"
        active = next((a for a in list(self._active.values()) if a.bench_id == bench_id), None)
        if active is not None:
            active.worker.estop()
        return (active.run_id if active else None), problem

    def shutdown(self, timeout_s: float = 30.0) -> None:
        """Abort every run and wait for its safe state and its last chunk to be stored."""
        for run_id in list(self._active):
            self.stop(run_id, "abort")
        end = time.monotonic() + timeout_s
        for thread in list(self._threads.values()):
            thread.join(max(end - time.monotonic(), 0.1))
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)

    # -- following a run (its own thread) -------------------------------------------------
    def _follow(self, a: Active) -> None:
        summary: dict[str, Any] | None = None
        failure = ""
        try:
            while summary is None:
                try:
                    message = a.worker.next(0.5)
                except BenchError as exc:
                    failure = str(exc)
                    break
                if message is None:
                    self._report_bench(a, seen=False)
                    continue
                kind = message[0]
                if kind == "chunk":
                    self._take_chunk(a, message[1], message[2], message[3])
                elif kind == "error":
                    failure = str(message[1])
                    break
                else:
                    summary = message[1]
        except Exception as exc:  # never leave a run "running" because of a bug here
            log.exception("following run %s failed", a.run_id)
            failure = f"the service failed while following the run: {exc}"
        finally:
            a.worker.close()
            self._finish(a, summary, failure)

    def _report_bench(self, a: Active, *, seen: bool) -> None:
        monitor = self.monitors.get(a.bench_id) if a.bench_id else None
        if monitor is not None:
            monitor.from_run(a.run_id, seen=seen)

    def _take_chunk(self, a: Active, rows: np.ndarray, events: list[Event], wall_s: float) -> None:
        a.samples += len(rows)
        a.pending.append(rows)
        a.blocks.append(rows)
        a.events += events
        a.unstored += events
        a.t_s = float(rows[-1, COLUMN["t_s"]])
        for e in events:
            if e.kind == "step":
                a.step_index = int(rows[-1, COLUMN["step"]])
                a.step_started_s = e.t_s
        self._track_stop(a, rows)
        if sum(len(p) for p in a.pending) >= STORE_SAMPLES:
            self._store_pending(a)
        self._report_bench(a, seen=True)
        self.live.publish(a.run_id, self._frame(a, rows, events) | {"wall_s": wall_s})

    def _track_stop(self, a: Active, rows: np.ndarray) -> None:
        """The current brake step's samples (the load simulation running), and its E so far
        every second."""
        steps = rows[:, COLUMN["step"]]
        index = int(steps[-1])
        braking = 0 <= index < len(a.plan.steps) and a.plan.steps[index].kind == "brake"
        model_on = np.isfinite(rows[:, COLUMN["target_rpm_left"]]) & (steps == index)
        if not braking or not model_on.any():
            a.stop_rows = None
            return
        if a.stop_rows is None:
            a.stop_rows, a.live_e = [], {}
        a.stop_rows.append(rows[model_on])
        if a.t_s - a.live_e_at >= LIVE_E_EVERY_S:
            a.live_e_at = a.t_s
            self._stop_error(a, a.plan.steps[index])

    def _stop_error(self, a: Active, step: Step) -> None:
        """Submit the current stop's E; skipped while the previous one is still computing."""
        if a.live_e_pending:
            return
        rows = np.concatenate(a.stop_rows or [])
        a.live_e_pending = True
        future = self._analysis().submit(stop_error, a.settings, step, rows)

        def done(f: Future[dict[str, float | None]]) -> None:
            a.live_e_pending = False
            if not f.cancelled() and f.exception() is None and a.stop_rows is not None:
                a.live_e = f.result()

        future.add_done_callback(done)

    def _analysis(self) -> ProcessPoolExecutor:
        """The live-E process, started (and its imports done) before the first run needs it."""
        with self._lock:
            if self._pool is None:
                self._pool = ProcessPoolExecutor(
                    1, mp_context=mp.get_context("spawn"), initializer=analysis_process
                )
                self._pool.submit(int)  # a worker process is started on the first submission
            return self._pool

    def _frame(self, a: Active, rows: np.ndarray, events: list[Event]) -> dict[str, Any]:
        reduced = minmax(rows, _LIVE_COLUMNS, LIVE_POINTS)
        return {
            "type": "frame",
            "run_id": a.run_id,
            "t_s": _finite_list(reduced[:, 0]),
            "channels": {
                name: _finite_list(reduced[:, k + 1]) for k, name in enumerate(LIVE_CHANNELS)
            },
            "e": a.live_e,
            "progress": a.progress(),
            "events": [e.as_json() for e in events],
        }

    def _store_pending(self, a: Active, *, run_fields: dict[str, Any] | None = None) -> None:
        rows = np.concatenate(a.pending) if a.pending else None
        with self.store.session() as s:
            if rows is not None and len(rows):
                append_chunk(s, a.run_id, a.seq, rows)
                a.seq += 1
            for e in a.unstored:
                s.add(
                    EventRow(
                        run_id=a.run_id,
                        t_s=e.t_s,
                        kind=e.kind,
                        cause=e.cause,
                        detail=e.detail,
                        value=e.value,
                    )
                )
            run = s.get(Run, a.run_id)
            assert run is not None
            run.step_index = a.step_index
            for key, value in (run_fields or {}).items():
                setattr(run, key, value)
        a.pending, a.unstored = [], []

    def _finish(self, a: Active, summary: dict[str, Any] | None, failure: str) -> None:
        fields: dict[str, Any] = {"ended_at": datetime.now(UTC)}
        try:
            if summary is None:
                fields |= {"status": "failed", "outcome_detail": failure}
                a.unstored.append(Event(a.t_s, "service", "worker_failed", failure))
            else:
                a.unstored += [e for e in summary["events"] if e not in a.events]
                results = self._analyse(a, summary)
                verdicts = [r["verdict"] for r in results]
                passed = (
                    summary["outcome"] == "completed"
                    and bool(verdicts)
                    and all(v == "pass" for v in verdicts)
                )
                end = [e for e in summary["events"] if e.kind == "end"]
                fields |= {
                    "status": summary["outcome"],
                    "results": results,
                    "verdict": "pass" if passed else "fail",
                    "summary": self._figures(summary),
                    "outcome_detail": end[-1].detail if end else "",
                }
            self._store_pending(a, run_fields=fields)
        except Exception:
            log.exception("storing the end of run %s failed", a.run_id)
            with self.store.session() as s:
                run = s.get(Run, a.run_id)
                if run is not None:
                    run.status, run.ended_at = "failed", fields["ended_at"]
        finally:
            with self._lock:
                self._active.pop(a.run_id, None)
                self._threads.pop(a.run_id, None)
            monitor = self.monitors.get(a.bench_id) if a.bench_id else None
            if monitor is not None:
                cause = _estop_cause(summary)
                if cause is not None:
                    monitor.latched(f"run {a.run_id} ended in an e-stop ({cause})")
                monitor.from_run(None, seen=False, state=monitor.status.state)
                monitor.busy.clear()
            self.live.publish(
                a.run_id,
                {
                    "type": "end",
                    "run_id": a.run_id,
                    "status": fields.get("status"),
                    "verdict": fields.get("verdict"),
                    "results": fields.get("results", []),
                },
            )

    def _analyse(self, a: Active, summary: dict[str, Any]) -> list[dict[str, Any]]:
        if not a.blocks:
            return []
        data = np.concatenate(a.blocks)
        return [s.as_json() for s in analyse_run(data, summary["stops"], a.settings)]

    @staticmethod
    def _figures(summary: dict[str, Any]) -> dict[str, Any]:
        pacing = summary.get("pacing")
        load, fps = summary.get("bus_load"), summary.get("frames_per_s")
        return {
            "loop": pacing_json(pacing),
            "bus": {
                "load": load if load is not None and math.isfinite(load) else None,
                "frames_per_s": fps if fps is not None and math.isfinite(fps) else None,
                "rejected": summary.get("rejected", {}),
            },
        }
