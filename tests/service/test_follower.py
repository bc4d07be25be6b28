"""Following a run, in-process: a scripted worker, a real store, a bench monitor that records what
it is told. A hung worker, a failing store, a worker that never began, a normal end, a bench
agent out of reach for a while."""

from __future__ import annotations

import collections
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import select

from trackbench.contracts.channels import CHANNELS, COLUMN
from trackbench.contracts.events import Event, EventKind, StopCause
from trackbench.contracts.messages import (
    ChunkMessage,
    Failed,
    Finished,
    RunSummary,
    Started,
    Unreachable,
)
from trackbench.service import follower as following
from trackbench.service.active import Active
from trackbench.service.compute import ComputePool
from trackbench.service.follower import HUNG_STOP_WAIT_S, Follower
from trackbench.service.live import LiveHub
from trackbench.store.db import Store, sqlite_url, upgrade
from trackbench.store.models import BenchRow, EventRow, Run, VehicleVersion
from trackbench.store.reserve import DiskReserve
from trackbench.worker.plan import paper_plan
from trackbench.worker.run import HUNG_S
from trackbench.worker.settings import LoopSettings


class ScriptedWorker:
    """What BenchRun gives the follower: its messages in order, then silence."""

    hung_s = HUNG_S

    def __init__(self, *messages: object, after_stop: tuple[object, ...] = ()) -> None:
        self.messages = collections.deque(messages)
        self.after_stop = after_stop
        self.orders: list[tuple[str, float | None]] = []

    def next(self, timeout_s: float = 1.0):
        if self.messages:
            message = self.messages.popleft()
            if isinstance(message, Unreachable):
                time.sleep(timeout_s)  # as RemoteRun: a wait on its empty queue
            return message
        time.sleep(timeout_s)
        return None

    def stop_safely(self, timeout_s: float):
        self.orders.append(("stop_safely", timeout_s))
        return list(self.after_stop)

    def estop(self) -> None:
        self.orders.append(("estop", None))


class Monitor:
    """A bench monitor that records presses and latches."""

    def __init__(self) -> None:
        self.presses: list[str] = []
        self.latches: list[str] = []
        self.busy = threading.Event()
        self.busy.set()
        self.status = type("Status", (), {"state": "running"})()

    def press(self, by: str) -> str:
        self.presses.append(by)
        return ""

    def latched(self, by: str) -> None:
        self.latches.append(by)

    def from_run(self, run_id, *, seen: bool, state: str = "running") -> None:
        pass


@pytest.fixture
def store(tmp_path: Path):
    url = sqlite_url(tmp_path)
    upgrade(url)
    store = Store(url)
    yield store
    store.close()


def chunk(t0: float, n: int = 40) -> ChunkMessage:
    rows = np.full((n, len(CHANNELS)), np.nan)
    rows[:, COLUMN["t_s"]] = t0 + 0.001 * np.arange(n)
    rows[:, COLUMN["step"]] = 0
    return ChunkMessage(rows, [], time.time())


def follow(store: Store, tmp_path: Path, worker: ScriptedWorker) -> tuple[Run, Monitor, list]:
    with store.session() as s:
        bench = BenchRow(name="b", bus="interface=virtual")
        vehicle = VehicleVersion(name="v", version=1, parameters={})
        s.add_all([bench, vehicle])
        s.flush()
        run = Run(
            bench_id=bench.id, vehicle_id=vehicle.id, plan_name="p", plan={}, status="running"
        )
        s.add(run)
        s.flush()
        run_id, bench_id = run.id, bench.id
    plan = paper_plan()
    active = Active(run_id, bench_id, worker, plan, LoopSettings(), [1.0] * len(plan.steps))  # type: ignore[arg-type]
    monitor, done = Monitor(), []
    with ThreadPoolExecutor(1) as executor:
        pool = ComputePool(executor)
        Follower(active, store, LiveHub(), pool, monitor, DiskReserve(tmp_path), done.append).run()  # type: ignore[arg-type]
    with store.session() as s:
        row = s.get(Run, run_id)
        assert row is not None
        events = list(s.scalars(select(EventRow).where(EventRow.run_id == run_id)))
    assert done == [active]
    return row, monitor, events


@pytest.mark.realtime
def test_a_worker_silent_once_its_loop_runs_is_hung_and_the_bench_estopped(store, tmp_path):
    worker = ScriptedWorker(Started(time.time()), chunk(0.0), chunk(0.04))
    run, monitor, events = follow(store, tmp_path, worker)
    assert run.status == "failed" and "hung" in run.outcome_detail
    assert monitor.presses and "worker_hung" in monitor.presses[0]
    assert worker.orders == [("stop_safely", HUNG_STOP_WAIT_S)]  # after the press, bounded
    assert [(e.kind, e.cause) for e in events] == [("service", "worker_hung")]


def test_a_store_that_fails_stops_the_run_safely_and_ends_it_failed(store, tmp_path, monkeypatch):
    def full(*_: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(following, "append_chunk", full)
    worker = ScriptedWorker(Started(time.time()), *(chunk(0.04 * k) for k in range(30)))
    run, monitor, events = follow(store, tmp_path, worker)
    assert run.status == "failed" and "the store failed: [Errno 28]" in run.outcome_detail
    assert "store_failed" in monitor.presses[0]
    assert worker.orders[0][0] == "stop_safely"
    assert [(e.kind, e.cause) for e in events] == [("service", "store_failed")]


def test_a_worker_that_never_began_its_loop_commanded_nothing_no_estop(store, tmp_path):
    worker = ScriptedWorker(Failed("the bench's e-stop is latched: reset it first"))
    run, monitor, _ = follow(store, tmp_path, worker)
    assert run.status == "failed" and "latched" in run.outcome_detail
    assert monitor.presses == []


def test_a_run_that_ends_is_stored_with_its_verdict_and_an_estop_end_latches(store, tmp_path):
    end = [
        Event(0.05, EventKind.SAFE_STATE, StopCause.OPERATOR, "e-stop from the operator"),
        Event(0.08, EventKind.END, StopCause.OPERATOR, "spindles at rest"),
    ]
    summary = RunSummary("aborted", end, [])
    worker = ScriptedWorker(Started(time.time()), chunk(0.0), chunk(0.04), Finished(summary))
    run, monitor, events = follow(store, tmp_path, worker)
    assert (run.status, run.verdict, run.samples) == ("aborted", "incomplete", 80)
    assert monitor.latches == [f"run {run.id} ended in an e-stop (operator)"]
    assert [e.cause for e in events] == ["operator", "operator"]


@pytest.mark.realtime
def test_an_agent_out_of_reach_is_an_outage_with_its_length_not_a_hang(store, tmp_path):
    """Unreachable for 2 s (4× hung_s): the run goes on once the agent is back, and the outage
    is two events at the run time last heard, the second with its length."""
    lost = time.monotonic()
    away = [Unreachable(lost)] * 20  # one per POLL_S: 2 s
    end = RunSummary("completed", [Event(0.2, EventKind.END, StopCause.END, "plan done")], [])
    worker = ScriptedWorker(Started(time.time()), chunk(0.0), *away, chunk(0.04), Finished(end))
    run, monitor, events = follow(store, tmp_path, worker)
    assert run.status == "completed" and monitor.presses == []
    outage = [(e.cause, e.t_s) for e in events if e.kind == "service"]
    assert outage == [("agent_link_lost", 0.039), ("agent_link_restored", 0.039)]
    restored = next(e for e in events if e.cause == "agent_link_restored")
    assert restored.value >= 1.5 and "connected again after" in restored.detail
