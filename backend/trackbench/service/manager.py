"""The runs in progress: which run holds which bench, launching one, stopping one.

A launch (`launch`) is, in order: the bench checked as for a queued start (admission.py
`bench_refusal`: no critical alarm unacknowledged, its e-stop not latched, linked), then reserved
under the lock (free, the dry-run capacity), the run's status moved from created to starting by a
conditional update committed at once (so that a DELETE racing it gets a 409, and a second launch
too), then the worker spawned outside any lock, then `running`. Every check that is not about
the bench happened when the run was created (admission.py). The lock guards the registry only:
it is never held while a process starts, a stop is simulated or a frame is sent, so an e-stop
never waits for it. Each run is then followed in a thread of its own (follower.py).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import update
from sqlalchemy.orm import Session

from trackbench.bench.bus import BusConfig
from trackbench.contracts.plans import Plan
from trackbench.service import calibration
from trackbench.service.active import Active, Worker
from trackbench.service.admission import (
    BusyError,
    CalibrationError,
    Caps,
    HoldError,
    LatchedError,
    bench_refusal,
    check_hold_room,
    check_room,
    launch_order,
    loop_settings,
    stored_estimates,
)
from trackbench.service.agents import RemoteBench
from trackbench.service.compute import ComputePool
from trackbench.service.follower import Follower
from trackbench.service.live import LiveHub
from trackbench.service.monitor import BenchHandle, BenchMonitor
from trackbench.store.db import Store
from trackbench.store.models import BenchRow, Run, VehicleVersion
from trackbench.store.reserve import DiskReserve
from trackbench.worker.hold import HoldState
from trackbench.worker.plan import parse_plan
from trackbench.worker.run import BenchRun
from trackbench.worker.settings import LoopSettings

__all__ = ["BusyError", "HoldError", "LatchedError", "RunManager"]


@dataclass(frozen=True)
class _Reserved:
    """A bench (or a dry-run slot) held while its run starts."""

    run_id: int
    bench_id: int | None
    operator: str


def _calibrated(s: Session, run: Run, bench: BenchRow, override: str | None) -> dict[str, Any]:
    """The run's settings with the bench's calibration state (the loop applies its gains, the
    report shows it); CalibrationError for an overdue sensor unless `override` says why."""
    current = calibration.states(s, bench.id)
    late = calibration.overdue_sentence(bench.name, current)
    if late and override is None:
        raise CalibrationError(late)
    extra = {"calibration_override": override} if late else {}
    return run.settings | {"calibration": current} | extra


class RunManager:
    """Launches runs and follows them to their end; one run per bench at a time.

    A live frame's `wall_s` is the UNIX time its newest sample was handed on by the worker: a
    client on the same clock measures the live latency as its receive time minus `wall_s`.
    """

    def __init__(
        self,
        store: Store,
        live: LiveHub,
        monitors: dict[int, BenchHandle],
        pool: ComputePool,
        data_dir: Path,
        caps: Caps | None = None,
    ) -> None:
        self.store, self.live, self.monitors, self.pool = store, live, monitors, pool
        self.data_dir, self.caps = data_dir, caps or Caps()
        self.reserve = DiskReserve(data_dir)
        self.reserve.keep()
        self._lock = threading.Lock()
        self._runs: dict[int, Active | _Reserved] = {}
        self._threads: dict[int, threading.Thread] = {}

    # -- queries (no lock: a dict read is atomic, a run that ends meanwhile is simply gone) ---
    def active(self, run_id: int) -> Active | None:
        run = self._runs.get(run_id)
        return run if isinstance(run, Active) else None

    def bench_run(self, bench_id: int) -> int | None:
        """The run that holds the bench, if any."""
        return next((r.run_id for r in list(self._runs.values()) if r.bench_id == bench_id), None)

    # -- launching ------------------------------------------------------------------------
    def launch(self, run_id: int, override: str | None = None) -> None:
        """Start the run's worker. KeyError: no such run; ValueError: not a created run;
        BusyError: the bench is taken, latched (LatchedError), unlinked, holds a critical alarm
        nobody has acknowledged (AlarmError) or an overdue sensor (CalibrationError: an admin's
        `override`, a reason, launches anyway), or the dry-run capacity is taken."""
        with self.store.session() as s:
            run = s.get(Run, run_id)
            if run is None:
                raise KeyError(run_id)
            bench, vehicle = s.get(BenchRow, run.bench_id), s.get(VehicleVersion, run.vehicle_id)
            assert bench is not None and vehicle is not None
            dry = run.kind == "dry_run"
            plan = parse_plan(run.plan, run.plan_name)
            plan_json = {"plan": run.plan, "plan_name": run.plan_name}
            # stored with the start itself (`_starting`): a run deleted meanwhile is not written
            run_settings = run.settings if dry else _calibrated(s, run, bench, override)
            order = launch_order(run, bench, vehicle) | plan_json | {"settings": run_settings}
            settings = loop_settings(order)
            steps_s = stored_estimates(run) or self.pool.estimates(plan, settings)
            operator, name, bus = run.operator, bench.name, bench.bus
            bench_id = None if dry else bench.id
            refusal = None if dry else bench_refusal(s, bench.id, name, self.monitors.get(bench.id))
            if refusal is not None:
                raise refusal
        check_room(self.data_dir, plan, settings.period_s)
        self._reserve(run_id, bench_id, name, operator)
        try:
            self._starting(run_id, run_settings)
        except ValueError:
            self._free_bench(run_id)
            raise
        try:
            worker = self._worker(run_id, bench_id, bus, plan, settings, order)
        except Exception as exc:  # no worker, nothing moves: the run ends failed, the cause kept
            self._spawn_failed(run_id, exc)
            raise
        self._follow(Active(run_id, bench_id, worker, plan, settings, steps_s, operator), dry)

    def _worker(
        self,
        run_id: int,
        bench_id: int | None,
        bus: str,
        plan: Plan,
        settings: LoopSettings,
        order: dict[str, Any],
    ) -> Worker:
        """The run's worker: a process of this service on the bench's bus (or, bench None, a
        dry run's on the twin's model), or the bench's agent's (issue 17)."""
        monitor = self.monitors.get(bench_id) if bench_id is not None else None
        if isinstance(monitor, RemoteBench):
            return monitor.launch(run_id, plan, order)
        if bench_id is None:
            return BenchRun(plan, settings, None)
        config = monitor.config if isinstance(monitor, BenchMonitor) else BusConfig.parse(bus)
        return BenchRun(plan, settings, config)

    def _reserve(self, run_id: int, bench_id: int | None, name: str, operator: str) -> None:
        with self._lock:
            if bench_id is None:
                dry = [r for r in self._runs.values() if r.bench_id is None]
                if len(dry) >= self.caps.dry_runs:
                    raise BusyError(f"{len(dry)} dry runs are running, the most at a time")
                mine = sum(r.operator == operator for r in dry)
                if mine >= self.caps.dry_runs_per_user:
                    raise BusyError(f"{operator} has a dry run running already; wait for it")
            else:
                holder = next(
                    (r.run_id for r in self._runs.values() if r.bench_id == bench_id), None
                )
                if holder is not None:
                    raise BusyError(f"bench {name} is running run {holder}; abort it or wait")
                monitor = self.monitors.get(bench_id)
                if monitor is not None:
                    monitor.busy.set()
            self._runs[run_id] = _Reserved(run_id, bench_id, operator)

    def _starting(self, run_id: int, settings: dict[str, Any]) -> None:
        """created → starting with the settings it starts with, committed at once; ValueError
        if the run is not created (a DELETE or another launch came first)."""
        with self.store.session() as s:
            changed = s.execute(
                update(Run)
                .where(Run.id == run_id, Run.status == "created")
                .values(status="starting", started_at=datetime.now(UTC), settings=settings)
            )
            if changed.rowcount != 1:  # type: ignore[attr-defined]
                status = s.get(Run, run_id)
                now = status.status if status else "deleted"
                raise ValueError(f"run {run_id} is {now}; only a created run can start")

    def _spawn_failed(self, run_id: int, exc: Exception) -> None:
        with self.store.session() as s:
            s.execute(
                update(Run)
                .where(Run.id == run_id)
                .values(
                    status="failed",
                    ended_at=datetime.now(UTC),
                    outcome_detail=f"the worker could not start: {exc}",
                )
            )
        self._free_bench(run_id)

    def _follow(self, active: Active, dry: bool) -> None:
        with self.store.session() as s:
            s.execute(
                update(Run)
                .where(Run.id == active.run_id)
                .values(status="running", steps_total=len(active.plan.steps))
            )
        monitor = None if dry else self.monitors.get(active.bench_id or 0)
        follower = Follower(
            active, self.store, self.live, self.pool, monitor, self.reserve, self._ended
        )
        thread = threading.Thread(target=follower.run, name=f"run-{active.run_id}", daemon=True)
        with self._lock:
            self._runs[active.run_id] = active
            self._threads[active.run_id] = thread
        thread.start()

    def _ended(self, active: Active) -> None:
        with self._lock:
            self._runs.pop(active.run_id, None)
            self._threads.pop(active.run_id, None)

    def _free_bench(self, run_id: int) -> None:
        with self._lock:
            reserved = self._runs.pop(run_id, None)
        if reserved is not None and reserved.bench_id is not None:
            monitor = self.monitors.get(reserved.bench_id)
            if monitor is not None:
                monitor.busy.clear()

    # -- stopping -------------------------------------------------------------------------
    def stop(self, run_id: int, order: str, by: str = "the service") -> bool:
        """Order a running run into its safe state (`estop` or `abort`); False if not running.
        An e-stop goes to the worker (a pipe: at once, and its run records the operator as the
        source) and then, should the worker hang, to the bench itself."""
        active = self.active(run_id)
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

    # -- holding (worker/hold.py) ----------------------------------------------------------
    def hold(self, run_id: int) -> None:
        """Order a running bench run into a hold. HoldError: not running, a dry run, held
        already; BusyError: no room on the disk for a hold's record."""
        active = self._holdable(run_id)
        if active.hold is not None:
            raise HoldError(f"run {run_id} is held already")
        check_hold_room(self.data_dir, active.settings.period_s)
        active.worker.hold()
        active.hold_ordered()  # a second hold is refused before the loop's event comes

    def resume(self, run_id: int) -> None:
        """Repeat a held run's step, once its spindles rest and the bench checks again as for
        a launch: linked, its e-stop not latched, no critical alarm unacknowledged."""
        active = self._holdable(run_id)
        if active.hold != HoldState.HELD:
            state = "not held" if active.hold is None else "held, its spindles not at rest yet"
            raise HoldError(f"run {run_id} is {state}: nothing to resume")
        assert active.bench_id is not None
        with self.store.session() as s:
            bench = s.get(BenchRow, active.bench_id)
            name = bench.name if bench else str(active.bench_id)
            refusal = bench_refusal(s, active.bench_id, name, self.monitors.get(active.bench_id))
        if refusal is not None:
            raise refusal
        active.worker.resume()

    def _holdable(self, run_id: int) -> Active:
        active = self.active(run_id)
        if active is None:
            raise HoldError(f"run {run_id} is not running: only a running run can be held")
        if active.bench_id is None:
            raise HoldError(f"run {run_id} is a dry run: it holds no bench")
        return active

    def estop_bench(self, bench_id: int, by: str) -> tuple[int | None, str]:
        """E-stop the bench itself at once, then whatever runs on it; (run id, problem). Takes
        no lock and waits for nothing: a run that ends meanwhile is simply gone."""
        monitor = self.monitors.get(bench_id)
        problem = monitor.press(f"{by}: bench e-stop") if monitor else "the bench has no bus"
        run_id = self.bench_run(bench_id)
        active = self.active(run_id) if run_id is not None else None
        if active is not None:
            active.worker.estop()
        return run_id, problem

    def shutdown(self, timeout_s: float = 30.0) -> None:
        """Abort every run and wait for its safe state and its last chunk to be stored."""
        for run_id in list(self._runs):
            self.stop(run_id, "abort")
        end = time.monotonic() + timeout_s
        for thread in list(self._threads.values()):
            thread.join(max(end - time.monotonic(), 0.1))
        self.pool.shutdown()
