"""The run queue kept in the store, and the thread that starts its entries (issue 17).

Every `TICK_S` (and at once after a change) the scheduler walks the queue in order. An entry
starts on the first bench it fits (service/queue.py) that is free, whose e-stop is not latched
and that has its link; the run manager's launch then makes its own checks (disk room, the
bench again). An entry whose benches are all busy, latched, unlinked or just given to an
earlier entry waits, and says why. Each transition is an event of the run (kind "queue"):
queued, moved, waiting (each new reason), starting, and removed, left (launched by hand) or
failed. A start is audited as the queue's, for the entry's owner.

One lock orders the thread and the API's changes, so an entry is never moved or removed while
it starts. The e-stop never takes it (manager.py).
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import delete, func, select
from sqlalchemy.orm import Session

from trackbench.service import calibration
from trackbench.service.accounts import Principal
from trackbench.service.admission import BusyError, bench_refusal, stored_estimates
from trackbench.service.manager import RunManager
from trackbench.service.monitor import BenchHandle
from trackbench.service.queue import (
    Lane,
    MoveError,
    Wanted,
    bench_kind,
    estimated_starts,
    fits,
    reordered,
)
from trackbench.store.db import Store
from trackbench.store.models import AuditEntry, BenchRow, EventRow, QueueEntry, Run

log = logging.getLogger(__name__)

TICK_S = 0.5  # a freed bench takes its next run within this (the monitor probes once a second)

__all__ = ["MoveError", "QueueError", "Scheduler"]


class QueueError(Exception):
    """An entry that cannot be made (a 409 or 422 with the sentence)."""

    def __init__(self, status: int, reason: str) -> None:
        super().__init__(reason)
        self.status = status


@dataclass(frozen=True)
class _Bench:
    id: int
    name: str
    kind: str
    link_timeout_s: float


def _event(s: Session, run_id: int, cause: str, detail: str) -> None:
    """A queue transition of the run; before its start, so at t 0 with the wall time said."""
    at = f"{datetime.now(UTC):%H:%M:%S} UTC"
    s.add(EventRow(run_id=run_id, t_s=0.0, kind="queue", cause=cause, detail=f"{at}: {detail}"))


class Scheduler:
    def __init__(self, store: Store, manager: RunManager, monitors: dict[int, BenchHandle]) -> None:
        self.store, self.manager, self.monitors = store, manager, monitors
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="queue", daemon=True)

    def start(self) -> Scheduler:
        self._thread.start()
        return self

    def stop(self) -> None:
        """No entry starts after this returns."""
        self._stop.set()
        self._wake.set()
        self._thread.join(10.0)

    # -- changes (the API's) ------------------------------------------------------------------
    def add(self, run_id: int, who: Principal, any_bench: bool) -> int:
        """Queue a created bench run of the caller's at the end; the entry's id. KeyError: no
        such run; PermissionError: someone else's; QueueError: not a run that can wait."""
        with self._lock, self.store.session() as s:
            run = s.get(Run, run_id)
            if run is None:
                raise KeyError(run_id)
            if not who.owns(run.operator):
                raise PermissionError(
                    f"Run {run_id} is {run.operator}'s: only they or an admin may queue it."
                )
            if run.kind != "bench":
                raise QueueError(422, "a dry run needs no bench: launch it, it starts at once")
            if run.status != "created":
                raise QueueError(409, f"run {run_id} is {run.status}: only a created run waits")
            if s.scalar(select(QueueEntry.id).where(QueueEntry.run_id == run_id)) is not None:
                raise QueueError(409, f"run {run_id} is queued already")
            bench = s.get(BenchRow, run.bench_id)
            assert bench is not None
            kind = bench_kind(bench.axle, bench.twin)
            last = s.scalar(select(func.max(QueueEntry.position))) or 0
            entry = QueueEntry(
                run_id=run_id,
                bench_id=None if any_bench else bench.id,
                kind=kind,
                position=last + 1,
                owner=run.operator,
            )
            s.add(entry)
            where = f"any {kind} bench" if any_bench else bench.name
            _event(s, run_id, "queued", f"queued by {who.username} for {where}")
            s.flush()
            entry_id = entry.id
        self._wake.set()
        return entry_id

    def move(self, entry_id: int, position: int, who: Principal) -> None:
        """Move an entry to `position` (1 = the head). KeyError: no such entry; MoveError:
        the move passes someone else's entry (queue.py reordered)."""
        with self._lock, self.store.session() as s:
            entries = list(s.scalars(select(QueueEntry).order_by(QueueEntry.position)))
            moving = next((e for e in entries if e.id == entry_id), None)
            if moving is None:
                raise KeyError(entry_id)
            order = [(e.id, e.owner) for e in entries]
            ids = reordered(order, entry_id, position, who.owns)
            by_id = {e.id: e for e in entries}
            for n, entry in enumerate(ids, start=1):
                by_id[entry].position = n
            _event(
                s,
                moving.run_id,
                "moved",
                f"moved to place {ids.index(entry_id) + 1} by {who.username}",
            )
        self._wake.set()

    def remove(self, entry_id: int, who: Principal) -> int:
        """Take an entry out of the queue (its run stays, created); the run's id. KeyError: no
        such entry; PermissionError: someone else's."""
        with self._lock, self.store.session() as s:
            entry = s.get(QueueEntry, entry_id)
            if entry is None:
                raise KeyError(entry_id)
            if not who.owns(entry.owner):
                raise PermissionError(
                    f"Entry {entry_id} is {entry.owner}'s: only they or an admin may remove it."
                )
            s.delete(entry)
            _event(s, entry.run_id, "removed", f"removed from the queue by {who.username}")
            return entry.run_id

    # -- reading ------------------------------------------------------------------------------
    def entries(self, bench_id: int | None = None) -> list[dict[str, Any]]:
        """The queue in order with each entry's estimated start (queue.py estimated_starts);
        only the entries that may start on `bench_id`, if given."""
        with self.store.session() as s:
            rows = list(s.execute(select(QueueEntry, Run).join(Run).order_by(QueueEntry.position)))
            benches = self._benches(s)
            lanes = [self._lane(s, b) for b in benches.values()]
        wanted = [self._wanted(entry, run) for entry, run in rows]
        starts = estimated_starts(wanted, lanes)
        out = []
        places = zip(rows, starts, wanted, strict=True)
        for place, ((entry, run), (start_s, on), want) in enumerate(places, start=1):
            bench = benches.get(bench_id) if bench_id is not None else None
            if bench_id is not None and (bench is None or not fits(want, bench.id, bench.kind)):
                continue
            out.append(
                {
                    "id": entry.id,
                    "run_id": run.id,
                    "position": place,  # in the whole queue, 1 first
                    "owner": entry.owner,
                    "plan_name": run.plan_name,
                    "bench_id": entry.bench_id,
                    "bench_name": benches[entry.bench_id].name
                    if entry.bench_id in benches
                    else None,
                    "kind": entry.kind,
                    "queued_at": entry.queued_at,
                    "duration_s": round(want.duration_s, 1),
                    "estimated_start_s": None if start_s is None else round(start_s, 1),
                    "estimated_bench_id": on,
                    "waiting": entry.waiting,
                }
            )
        return out

    def _benches(self, s: Session) -> dict[int, _Bench]:
        return {
            b.id: _Bench(b.id, b.name, bench_kind(b.axle, b.twin), b.link_timeout_s)
            for b in s.scalars(select(BenchRow).order_by(BenchRow.id))
        }

    @staticmethod
    def _wanted(entry: QueueEntry, run: Run) -> Wanted:
        return Wanted(entry.bench_id, entry.kind, sum(stored_estimates(run) or []))

    def _lane(self, s: Session, bench: _Bench) -> Lane:
        """The bench free now, when its run's estimate ends, or (None) not until someone acts."""
        holder = self.manager.bench_run(bench.id)
        if holder is not None:
            active = self.manager.active(holder)
            return Lane(bench.id, bench.kind, active.progress()["remaining_s"] if active else 0.0)
        return Lane(bench.id, bench.kind, None if self._blocker(s, bench) else 0.0)

    def _running(self, bench: _Bench) -> str:
        holder = self.manager.bench_run(bench.id)
        return "" if holder is None else f"{bench.name} is running run {holder}"

    def _blocker(self, s: Session, bench: _Bench) -> str:
        """Why the bench cannot take a run now (admission.py's reasons, and an overdue sensor),
        or ""."""
        running = self._running(bench)
        if running:
            return running
        monitor = self.monitors.get(bench.id)
        if monitor is None:
            return f"{bench.name} has no agent connected"
        refusal = bench_refusal(s, bench.id, bench.name, monitor)
        if refusal is not None:
            return str(refusal)
        return calibration.overdue_sentence(bench.name, calibration.states(s, bench.id))

    # -- the thread ---------------------------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set():
            self._wake.wait(TICK_S)
            self._wake.clear()
            if self._stop.is_set():
                return
            try:
                self.tick()
            except Exception:  # a store hiccup must not end the queue: the next tick retries
                log.exception("the queue's pass failed; the next one retries")

    def tick(self) -> None:
        """Start every entry that can start now, in queue order; note why the others wait."""
        with self._lock:
            with self.store.session() as s:
                rows = list(
                    s.execute(
                        select(QueueEntry, Run.status).join(Run).order_by(QueueEntry.position)
                    )
                )
                benches = self._benches(s)
                # once a pass: a bench that turns free within it is taken at the next
                blockers = {b.id: self._blocker(s, b) for b in benches.values()}
            # bench → the run an earlier entry started there: a bench idle now that an earlier
            # entry could not take is busy, latched or unlinked for every later one as well
            claimed: dict[int, int] = {}
            for entry, status in rows:
                if status != "created":
                    self._drop(entry, f"run {entry.run_id} is {status}: it left the queue")
                    continue
                self._consider(entry, benches, blockers, claimed)

    def _consider(
        self,
        entry: QueueEntry,
        benches: dict[int, _Bench],
        blockers: dict[int, str],
        claimed: dict[int, int],
    ) -> None:
        want = Wanted(entry.bench_id, entry.kind, 0.0)
        fitting = [b for b in benches.values() if fits(want, b.id, b.kind)]
        reasons = [
            blockers[b.id]
            or (
                f"{b.name} is promised to run {claimed[b.id]}, queued before"
                if b.id in claimed
                else ""
            )
            for b in fitting
        ]
        ready = [b for b, why in zip(fitting, reasons, strict=True) if not why]
        if ready:  # promised even if its launch fails: no later entry takes it in this pass
            claimed[ready[0].id] = entry.run_id
            self._start(entry, ready[0])
            blockers[ready[0].id] = self._running(ready[0])
        else:
            self._waiting(entry, "; ".join(reasons) or f"no {entry.kind} bench is registered")

    def _waiting(self, entry: QueueEntry, why: str) -> None:
        if why == entry.waiting:
            return
        with self.store.session() as s:
            row = s.get(QueueEntry, entry.id)
            if row is not None:
                row.waiting = why
                _event(s, entry.run_id, "waiting", f"waits: {why}")

    def _drop(self, entry: QueueEntry, why: str = "", cause: str = "left") -> None:
        """Out of the queue, with an event saying why (none for a launch made)."""
        with self.store.session() as s:
            s.execute(delete(QueueEntry).where(QueueEntry.id == entry.id))
            if why and s.get(Run, entry.run_id) is not None:
                _event(s, entry.run_id, cause, why)

    def _start(self, entry: QueueEntry, bench: _Bench) -> None:
        """The run onto `bench` (an entry for any bench of its kind takes this bench and its
        link timeout) and launched, its entry kept until the launch is made: an entry whose
        launch finds the bench busy after all stays at its place and says why."""
        waited_s = (datetime.now(UTC) - entry.queued_at).total_seconds()
        with self.store.session() as s:
            run = s.get(Run, entry.run_id)
            assert run is not None
            if run.bench_id != bench.id:
                run.bench_id = bench.id
                run.settings = run.settings | {"link_timeout_s": bench.link_timeout_s}
            _event(s, run.id, "starting", f"starts on {bench.name} after {waited_s:.0f} s queued")
            detail = {"owner": entry.owner, "bench": bench.name}
            s.add(AuditEntry(actor="queue", action="launch", target=f"run {run.id}", detail=detail))
        try:
            self.manager.launch(entry.run_id)
        except BusyError as exc:
            self._waiting(entry, str(exc))
        except (KeyError, ValueError) as exc:  # deleted, or launched by hand meanwhile
            self._drop(entry, f"not started: {exc}")
        except Exception as exc:  # the worker did not start: the run is failed with the cause
            self._drop(entry, f"the launch failed: {exc}", "failed")
        else:
            self._drop(entry)
