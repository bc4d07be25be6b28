"""Following a run to its end, in a thread of its own.

The thread takes the worker's messages (contracts/messages.py). It appends the samples to the
store once a second of them is collected — one transaction with the events and the progress, so
that a crash of the API or of the worker loses at most that last second — and publishes a
decimated live frame per chunk. When the worker finishes, each stop's samples are read back
from the store (one stop at a time: bounded memory, however long the run) and analysed against
the reference vehicle; the result, the verdict and the loop and bus figures are stored with the
run.

Anything that goes wrong here orders the safe state before anything is killed: a worker that
sends nothing for its `hung_s` once its loop runs is hung, and the bench is e-stopped at once; a
store that fails (a full disk) or a bug in this thread e-stops the worker and waits for its safe
state; either way the run ends `failed` with the cause recorded. A worker on a bench agent's
PC (service/agents.py) may be out of reach for a while: the outage is recorded as two events
and is no hang, its agent keeping the bench safe meanwhile.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from concurrent.futures import Future
from datetime import UTC, datetime
from typing import Any

import numpy as np

from trackbench.analysis.decimate import minmax
from trackbench.bench.errors import BenchError
from trackbench.contracts.channels import COLUMN
from trackbench.contracts.events import CONTROLLED, Event, EventKind, StopCause
from trackbench.contracts.messages import (
    ChunkMessage,
    Failed,
    Finished,
    RunSummary,
    Started,
    Unreachable,
)
from trackbench.contracts.plans import Step
from trackbench.contracts.verdict import run_verdict
from trackbench.pacing import pacing_json
from trackbench.service import alarms
from trackbench.service.active import Active
from trackbench.service.compute import LIVE_E_EVERY_S, ComputePool
from trackbench.service.live import LiveHub
from trackbench.service.monitor import BenchHandle
from trackbench.store.db import Store
from trackbench.store.models import EventRow, Run
from trackbench.store.queries import append_chunk
from trackbench.store.reserve import DiskReserve
from trackbench.store.samples import read_rows
from trackbench.worker.run import SAFE_STOP_WAIT_S
from trackbench.worker.safety import default_limits

log = logging.getLogger(__name__)

STORE_SAMPLES = 1000  # one stored chunk per second at 1 kHz (issue 5: "one array per second")
LIVE_POINTS = 2  # per channel per live frame: the chunk's min and max, in order (decimate.py)
POLL_S = 0.1  # the worker's queue is looked at this often when it is quiet
STARTUP_S = 60.0  # spawn, imports and the bench's first frames, on a loaded machine
HUNG_STOP_WAIT_S = 5.0  # a hung worker's chance to end its safe state (the bench is e-stopped)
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


class RunFailure(Exception):  # noqa: N818 (a run that failed, not an error of ours)
    """The run cannot go on: `cause` (a StopCause), a sentence, and whether its loop ran (the
    bench may be moving: it is e-stopped; a worker that never began its loop commanded nothing)."""

    def __init__(self, cause: StopCause, detail: str, moving: bool = True) -> None:
        self.cause, self.detail, self.moving = cause, detail, moving
        super().__init__(detail)


class Follower:
    """Follows one run; `run()` is its thread's body; `done(active)` is called at the very end."""

    def __init__(
        self,
        active: Active,
        store: Store,
        live: LiveHub,
        pool: ComputePool,
        monitor: BenchHandle | None,
        reserve: DiskReserve | None,
        done: Callable[[Active], None],
    ) -> None:
        self.a, self.store, self.live, self.pool = active, store, live, pool
        self.monitor, self.reserve, self._done = monitor, reserve, done
        self._unreachable_since: float | None = None

    def run(self) -> None:
        summary: RunSummary | None = None
        failure: RunFailure | None = None
        try:
            summary = self._follow()
        except RunFailure as exc:
            failure = exc
        except Exception as exc:  # a bug here must still end in the safe state
            log.exception("following run %s failed", self.a.run_id)
            failure = RunFailure(StopCause.WORKER_FAULT, f"the service failed: {exc}")
        if failure is not None:
            summary = self._stop_safely(failure)
        self._finish(summary, failure)

    # -- the worker's messages --------------------------------------------------------------
    def _follow(self) -> RunSummary:
        worker, heard, started = self.a.worker, time.monotonic(), False
        while True:
            try:
                message = worker.next(POLL_S)
            except BenchError as exc:
                raise RunFailure(StopCause.WORKER_FAULT, str(exc), moving=started) from None
            now = time.monotonic()
            if isinstance(message, Unreachable):
                self._out_of_reach(message.since_s)
                heard = now
                continue
            if self._unreachable_since is not None:
                self._back_in_reach(now)
            if message is None:
                self._report_bench(seen=False)
                if now - heard > (worker.hung_s if started else STARTUP_S):
                    raise RunFailure(
                        StopCause.WORKER_HUNG,
                        f"the worker sent nothing for {now - heard:.1f} s: hung",
                        moving=started,
                    )
                continue
            heard = now
            if isinstance(message, Started):
                started = True
            elif isinstance(message, ChunkMessage):
                self._take_chunk(message)
            elif isinstance(message, Failed):
                raise RunFailure(StopCause.WORKER_FAULT, message.reason, moving=False)
            elif isinstance(message, Finished):
                return message.summary

    def _out_of_reach(self, since_s: float) -> None:
        if self._unreachable_since is None:
            self._unreachable_since = since_s
            self._service_event("agent_link_lost", "the bench agent is not connected")
        self._report_bench(seen=False)

    def _back_in_reach(self, now: float) -> None:
        outage_s = now - (self._unreachable_since or now)
        self._unreachable_since = None
        detail = f"the bench agent is connected again after {outage_s:.1f} s"
        self._service_event("agent_link_restored", detail, outage_s)

    def _service_event(self, cause: str, detail: str, value: float | None = None) -> None:
        """An event of the service's own, at the run time last heard; stored with the next
        chunk."""
        event = Event(self.a.t_s, EventKind.SERVICE, cause, detail, value)
        self.a.events.append(event)
        self.a.unstored.append(event)

    def _stop_safely(self, failure: RunFailure) -> RunSummary | None:
        """The bench e-stopped first if the worker is hung or gone, then the worker's own safe
        state, waited for (bounded) before it is killed; its last samples stored if possible."""
        if self.monitor is not None and failure.moving:
            self.monitor.press(f"the service: run {self.a.run_id} failed ({failure.cause})")
        hung = failure.cause == StopCause.WORKER_HUNG
        taken = self.a.worker.stop_safely(HUNG_STOP_WAIT_S if hung else SAFE_STOP_WAIT_S)
        for message in taken:
            if isinstance(message, ChunkMessage) and failure.cause != StopCause.STORE_FAILED:
                self.a.pending.append(message.rows)
                self.a.unstored += message.events
        return next((m.summary for m in taken if isinstance(m, Finished)), None)

    def _take_chunk(self, message: ChunkMessage) -> None:
        a, rows = self.a, message.rows
        a.samples += len(rows)
        a.pending.append(rows)
        a.events += message.events
        a.unstored += message.events
        a.t_s = float(rows[-1, COLUMN["t_s"]])
        for e in message.events:
            if e.kind == EventKind.STEP:
                a.step_index = int(rows[-1, COLUMN["step"]])
                a.step_started_s = e.t_s
            elif e.kind == EventKind.HOLD:
                a.took_hold_event(e)
        self._track_stop(rows)
        if sum(len(p) for p in a.pending) >= STORE_SAMPLES:
            self._store_pending()
        self._report_bench(seen=True)
        frame = self._frame(rows, message.events) | {"wall_s": message.wall_s}
        self.live.publish(a.run_id, frame)

    def _report_bench(self, *, seen: bool) -> None:
        if self.monitor is not None:
            self.monitor.from_run(self.a.run_id, seen=seen)

    # -- the current stop's E -----------------------------------------------------------------
    def _track_stop(self, rows: np.ndarray) -> None:
        """The current brake step's samples (the load simulation running), and its E so far
        every second."""
        a = self.a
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
            self._stop_error(a.plan.steps[index])

    def _stop_error(self, step: Step) -> None:
        """Submit the current stop's E; skipped while the previous one is still computing."""
        a = self.a
        if a.live_e_pending:
            return
        rows = np.concatenate(a.stop_rows or [])
        a.live_e_pending = True
        future = self.pool.stop_error(a.settings, step, rows)

        def done(f: Future[dict[str, float | None]]) -> None:
            a.live_e_pending = False
            if not f.cancelled() and f.exception() is None and a.stop_rows is not None:
                a.live_e = f.result()

        future.add_done_callback(done)

    def _frame(self, rows: np.ndarray, events: list[Event]) -> dict[str, Any]:
        reduced = minmax(rows, _LIVE_COLUMNS, LIVE_POINTS)
        return {
            "type": "frame",
            "run_id": self.a.run_id,
            "t_s": _finite_list(reduced[:, 0]),
            "channels": {
                name: _finite_list(reduced[:, k + 1]) for k, name in enumerate(LIVE_CHANNELS)
            },
            "e": self.a.live_e,
            "progress": self.a.progress(),
            "events": [e.as_json() for e in events],
        }

    # -- the store ------------------------------------------------------------------------
    def _store_pending(self, run_fields: dict[str, Any] | None = None) -> None:
        """The samples and events not stored yet, and the run's progress: one transaction.
        RunFailure (store_failed) when the store refuses them."""
        a = self.a
        rows = np.concatenate(a.pending) if a.pending else None
        try:
            with self.store.session() as s:
                if rows is not None and len(rows):
                    append_chunk(s, a.run_id, a.seq, rows)
                for e in a.unstored:
                    s.add(
                        EventRow(
                            run_id=a.run_id,
                            t_s=e.t_s,
                            kind=str(e.kind),
                            cause=str(e.cause),
                            detail=e.detail,
                            value=e.value,
                        )
                    )
                if a.bench_id is not None:  # a bench's alarms (a dry run's are predictions)
                    limits = a.settings.limits or default_limits(a.settings.bench)
                    alarms.record(s, a.run_id, a.bench_id, a.unstored, limits)
                    if run_fields is not None:  # the end: nothing is watched any more
                        alarms.close(s, a.run_id, a.t_s)
                run = s.get(Run, a.run_id)
                assert run is not None
                run.step_index = a.step_index
                for key, value in (run_fields or {}).items():
                    setattr(run, key, value)
        except Exception as exc:
            raise RunFailure(StopCause.STORE_FAILED, f"the store failed: {exc}") from exc
        if rows is not None and len(rows):
            a.seq += 1
        a.pending, a.unstored = [], []

    # -- the end ----------------------------------------------------------------------------
    def _finish(self, summary: RunSummary | None, failure: RunFailure | None) -> None:
        a = self.a
        fields: dict[str, Any] = {"ended_at": datetime.now(UTC)}
        if summary is not None:
            a.unstored += [e for e in summary.events if e not in a.events]
        if failure is not None:
            a.unstored.append(Event(a.t_s, EventKind.SERVICE, failure.cause, failure.detail))
        try:
            if failure is None and summary is not None:
                self._store_pending()  # the last samples first: the analysis reads them back
                fields |= self._results(summary)
            else:
                fields |= {"status": "failed", "outcome_detail": failure and failure.detail}
                if summary is not None:
                    fields["summary"] = _figures(summary)
            self._store_end(fields)
        except Exception:
            log.exception("storing the end of run %s failed", a.run_id)
        finally:
            self._released(summary, fields)

    def _results(self, summary: RunSummary) -> dict[str, Any]:
        results = self._analyse(summary)
        end = [e for e in summary.events if e.kind == EventKind.END]
        return {
            "status": summary.outcome,
            "results": results,
            "verdict": run_verdict(summary.outcome, [r["verdict"] for r in results]),
            "summary": _figures(summary),
            "outcome_detail": end[-1].detail if end else "",
        }

    def _analyse(self, summary: RunSummary) -> list[dict[str, Any]]:
        """Each stop read back from the store on its own, analysed in the compute process, and
        let go."""
        results = []
        for window in summary.stops:
            if window.last_sample <= window.first_sample:
                continue
            with self.store.session() as s:
                rows = read_rows(s, self.a.run_id, window.first_sample, window.last_sample)
            results += self.pool.stop_results(self.a.settings, window, rows, summary.link_lag_s)
        return results

    def _store_end(self, fields: dict[str, Any]) -> None:
        """The run's end and what is still unstored; if the store refuses that (a full disk),
        the end alone, in the room the reserve kept (the samples that did not fit are lost)."""
        try:
            self._store_pending(run_fields=fields)
        except RunFailure:
            if self.reserve is not None:
                self.reserve.release()
            self.a.pending = []
            self._store_pending(run_fields=fields)

    def _released(self, summary: RunSummary | None, fields: dict[str, Any]) -> None:
        """The bench free again (its latch kept if the run ended in an e-stop), the end live."""
        a = self.a
        if self.monitor is not None:
            cause = _estop_cause(summary)
            if cause is not None:
                self.monitor.latched(f"run {a.run_id} ended in an e-stop ({cause})")
            self.monitor.from_run(None, seen=False, state=self.monitor.status.state)
            self.monitor.busy.clear()
        self._done(a)
        end = {key: fields.get(key) for key in ("status", "verdict")}
        end["results"] = fields.get("results", [])
        self.live.publish(a.run_id, {"type": "end", "run_id": a.run_id, **end})


def _estop_cause(summary: RunSummary | None) -> str | None:
    """The e-stop cause a run ended with (its last safe state's, if not a controlled stop)."""
    causes = [e.cause for e in (summary.events if summary else []) if e.kind == "safe_state"]
    return causes[-1] if causes and causes[-1] not in CONTROLLED else None


def _figures(summary: RunSummary) -> dict[str, Any]:
    load, fps = summary.bus_load, summary.frames_per_s
    return {
        "loop": pacing_json(summary.pacing),
        "bus": {
            "load": load if load is not None and math.isfinite(load) else None,
            "frames_per_s": fps if fps is not None and math.isfinite(fps) else None,
            "rejected": summary.rejected,
        },
    }


def _finite_list(values: np.ndarray) -> list[float | None]:
    return [float(v) if math.isfinite(v) else None for v in values]
