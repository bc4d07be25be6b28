"""The run queue (issue 17): its pure rules (service/queue.py) and its scheduler against a real
store (service/scheduler.py), with a run manager that records launches instead of spawning."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime

import pytest
from sqlalchemy import select

from tests.store.conftest import new_run
from trackbench.service.accounts import Principal, rights_of
from trackbench.service.admission import BusyError
from trackbench.service.monitor import BenchStatus, Latch
from trackbench.service.queue import Lane, MoveError, Wanted, estimated_starts, reordered
from trackbench.service.scheduler import QueueError, Scheduler
from trackbench.store.db import Store, sqlite_url, upgrade
from trackbench.store.models import BenchRow, EventRow, QueueEntry, Run, VehicleVersion

TWIN = "rigid/twin"


def person(name: str, role: str = "technician") -> Principal:
    return Principal(name, role, 1, "session", rights_of(role))


# -- the estimate ------------------------------------------------------------------------------
def test_each_entry_takes_the_fitting_bench_free_first_and_holds_it_for_its_duration():
    lanes = [Lane(1, TWIN, 30.0), Lane(2, TWIN, 0.0), Lane(3, "rigid/hardware", 0.0)]
    entries = [
        Wanted(1, TWIN, 100.0),  # bench 1 only: after its current run
        Wanted(None, TWIN, 50.0),  # any twin: bench 2, idle
        Wanted(None, TWIN, 10.0),  # bench 1 at 130 s, bench 2 at 50 s: bench 2
        Wanted(1, TWIN, 20.0),  # behind the first on bench 1
        Wanted(None, "rigid/hardware", 5.0),
    ]
    assert estimated_starts(entries, lanes) == [
        (30.0, 1),
        (0.0, 2),
        (50.0, 2),
        (130.0, 1),
        (0.0, 3),
    ]


def test_an_entry_for_a_bench_that_can_start_nothing_has_no_estimate():
    lanes = [Lane(1, TWIN, None), Lane(2, TWIN, 5.0)]
    assert estimated_starts([Wanted(1, TWIN, 9.0), Wanted(None, TWIN, 9.0)], lanes) == [
        (None, None),
        (5.0, 2),
    ]
    assert estimated_starts([Wanted(None, "axle/twin", 1.0)], lanes) == [(None, None)]


# -- reordering --------------------------------------------------------------------------------
ORDER = [(1, "tech"), (2, "tech"), (3, "tina"), (4, "tech")]


def test_a_technician_reorders_their_own_entries():
    tech = person("tech")
    assert reordered(ORDER, 2, 1, tech.owns) == [2, 1, 3, 4]
    assert reordered(ORDER, 1, 99, person("admin", "admin").owns) == [2, 3, 4, 1]  # clipped
    assert reordered(ORDER, 4, 4, tech.owns) == [1, 2, 3, 4]


def test_a_technician_never_moves_an_entry_past_someone_elses():
    for entry, position in ((4, 1), (2, 4), (1, 3)):
        with pytest.raises(MoveError, match="entry 3 between is tina's"):
            reordered(ORDER, entry, position, person("tech").owns)
    assert reordered(ORDER, 4, 1, person("boss", "admin").owns) == [4, 1, 2, 3]


# -- the scheduler -----------------------------------------------------------------------------
@dataclass
class Monitor:
    """A bench handle as the scheduler reads it."""

    status: BenchStatus
    latch: Latch | None = None


class Manager:
    """Launches recorded (the run set running, its bench held) instead of spawned."""

    def __init__(self, store: Store) -> None:
        self.store = store
        self.holders: dict[int, int] = {}
        self.launched: list[tuple[int, int]] = []
        self.refuse: Exception | None = None

    def bench_run(self, bench_id: int) -> int | None:
        return self.holders.get(bench_id)

    def active(self, run_id: int) -> None:
        return None

    def launch(self, run_id: int) -> None:
        if self.refuse is not None:
            raise self.refuse
        with self.store.session() as s:
            run = s.get(Run, run_id)
            assert run is not None and run.status == "created"
            run.status = "running"
            bench = run.bench_id
        self.holders[bench] = run_id
        self.launched.append((run_id, bench))

    def end(self, bench_id: int) -> None:
        self.holders.pop(bench_id)


@pytest.fixture
def lab(tmp_path) -> Iterator[tuple[Store, Manager, dict[int, Monitor], Scheduler]]:
    url = sqlite_url(tmp_path)
    upgrade(url)
    store = Store(url)
    with store.session() as s:
        s.add_all(
            [
                BenchRow(name="bench-1", bus="", twin=True, link_timeout_s=0.02),
                BenchRow(name="bench-2", bus="", twin=True, link_timeout_s=0.05),
                BenchRow(name="rig", bus="", twin=False),
                VehicleVersion(name="tracked", version=1, parameters={}),
            ]
        )
    manager = Manager(store)
    monitors = {b: Monitor(BenchStatus(connected=True)) for b in (1, 2, 3)}
    yield store, manager, monitors, Scheduler(store, manager, monitors)  # type: ignore[arg-type]
    store.close()


def _run(store: Store, bench_id: int, operator: str = "tech", seconds: float = 10.0) -> int:
    return new_run(store, bench_id, operator=operator, settings={"step_estimates_s": [seconds]})


def _events(store: Store, run_id: int) -> list[str]:
    with store.session() as s:
        rows = s.scalars(select(EventRow).where(EventRow.run_id == run_id).order_by(EventRow.id))
        return [f"{e.cause}: {e.detail.split(': ', 1)[1]}" for e in rows if e.kind == "queue"]


def test_entries_start_in_order_one_bench_at_a_time_and_say_why_they_wait(lab):
    store, manager, _, queue = lab
    tech = person("tech")
    first, second, other = _run(store, 1), _run(store, 1), _run(store, 2)
    for run_id in (first, second, other):
        queue.add(run_id, tech, any_bench=False)
    queue.tick()
    assert manager.launched == [(first, 1), (other, 2)]  # the idle bench 2 did not wait
    assert [e["run_id"] for e in queue.entries()] == [second]
    assert queue.entries()[0]["waiting"] == f"bench-1 is running run {first}"
    queue.tick()  # nothing changed: no new event
    manager.end(1)
    queue.tick()
    assert manager.launched[-1] == (second, 1) and queue.entries() == []
    events = _events(store, second)
    assert events[0] == "queued: queued by tech for bench-1"
    assert events[1] == f"waiting: waits: bench-1 is running run {first}"
    assert events[2].startswith("starting: starts on bench-1 after") and len(events) == 3


def test_an_entry_for_any_bench_of_its_kind_takes_the_free_one_and_its_link_timeout(lab):
    store, manager, _, queue = lab
    manager.holders[1] = 999  # bench 1 is busy
    run_id = _run(store, 1)
    queue.add(run_id, person("tech"), any_bench=True)
    assert queue.entries()[0]["kind"] == TWIN and queue.entries()[0]["bench_id"] is None
    queue.tick()
    assert manager.launched == [(run_id, 2)]
    with store.session() as s:
        run = s.get(Run, run_id)
        assert run is not None and run.bench_id == 2 and run.settings["link_timeout_s"] == 0.05


def test_an_entry_for_any_bench_waits_for_all_of_its_kind_and_says_why(lab):
    store, manager, monitors, queue = lab
    monitors[2] = Monitor(BenchStatus(connected=False, detail="no frame from the bench"))
    manager.holders[1] = 999
    early, late = _run(store, 1), _run(store, 1)
    queue.add(early, person("tech"), any_bench=True)
    queue.add(late, person("tech"), any_bench=False)
    queue.tick()
    assert manager.launched == []
    waits = [e["waiting"] for e in queue.entries()]
    assert waits[0] == "bench-1 is running run 999; no link to bench-2: no frame from the bench"
    manager.end(1)
    queue.tick()
    assert manager.launched == [(early, 1)]
    assert queue.entries()[0]["waiting"] == f"bench-1 is running run {early}"


def test_a_later_entry_never_takes_a_bench_whose_earlier_start_failed_in_the_same_pass(lab):
    """Defect check: without the promise, the later entry is launched on the bench its
    predecessor could not start on (and is refused, or worse, starts ahead of it)."""
    store, manager, _, queue = lab
    early, late = _run(store, 1), _run(store, 1)
    queue.add(early, person("tech"), any_bench=False)
    queue.add(late, person("tech"), any_bench=False)
    manager.refuse = BusyError("the data directory has 3 MB free")
    queue.tick()
    waits = [(e["run_id"], e["waiting"]) for e in queue.entries()]
    assert waits == [
        (early, "the data directory has 3 MB free"),
        (late, f"bench-1 is promised to run {early}, queued before"),
    ]


def test_a_latched_bench_starts_nothing_and_has_no_estimate(lab):
    store, manager, monitors, queue = lab
    monitors[1].latch = Latch(since=datetime.now(UTC), by="tina: bench e-stop")
    run_id = _run(store, 1)
    queue.add(run_id, person("tech"), any_bench=False)
    queue.tick()
    (entry,) = queue.entries()
    assert manager.launched == [] and entry["estimated_start_s"] is None
    assert entry["waiting"].startswith("bench bench-1: its e-stop is latched (tina: bench e-stop")
    monitors[1].latch = None
    queue.tick()
    assert manager.launched == [(run_id, 1)]


def test_a_launch_refused_as_busy_puts_the_entry_back_at_its_place(lab):
    store, manager, _, queue = lab
    run_id = _run(store, 1)
    queue.add(run_id, person("tech"), any_bench=False)
    manager.refuse = BusyError("bench bench-1 is running run 7; abort it or wait")
    queue.tick()
    (entry,) = queue.entries()
    assert entry["run_id"] == run_id and entry["position"] == 1
    assert entry["waiting"] == "bench bench-1 is running run 7; abort it or wait"
    manager.refuse = None
    queue.tick()
    assert manager.launched == [(run_id, 1)]


def test_a_run_launched_by_hand_or_deleted_leaves_the_queue(lab):
    store, manager, _, queue = lab
    by_hand, deleted = _run(store, 3), _run(store, 3)
    queue.add(by_hand, person("tech"), any_bench=False)
    queue.add(deleted, person("tech"), any_bench=False)
    with store.session() as s:
        run = s.get(Run, by_hand)
        assert run is not None
        run.status = "running"
        s.delete(s.get(Run, deleted))
    queue.tick()
    assert manager.launched == [] and queue.entries() == []
    assert _events(store, by_hand)[-1] == f"left: run {by_hand} is running: it left the queue"
    with store.session() as s:
        assert s.scalars(select(QueueEntry)).all() == []


def test_only_a_created_bench_run_of_ones_own_is_queued_once(lab):
    store, _, _, queue = lab
    tech = person("tech")
    theirs, dry, ran = _run(store, 1, "tina"), new_run(store, 1, kind="dry_run"), _run(store, 1)
    with store.session() as s:
        run = s.get(Run, ran)
        assert run is not None
        run.status = "completed"
    with pytest.raises(PermissionError, match="tina's"):
        queue.add(theirs, tech, any_bench=False)
    with pytest.raises(QueueError, match="a dry run needs no bench") as refused:
        queue.add(dry, person("tech", "admin"), any_bench=False)
    assert refused.value.status == 422
    with pytest.raises(QueueError, match="is completed"):
        queue.add(ran, tech, any_bench=False)
    queue.add(theirs, person("admin", "admin"), any_bench=False)  # an admin queues anyone's
    with pytest.raises(QueueError, match="queued already"):
        queue.add(theirs, person("tina"), any_bench=False)
    with pytest.raises(KeyError):
        queue.add(12345, tech, any_bench=False)


def test_removing_an_entry_keeps_its_run_and_is_the_owners_or_an_admins(lab):
    store, _, monitors, queue = lab
    monitors[1].latch = Latch(since=datetime.now(UTC), by="x")
    mine, theirs = _run(store, 1), _run(store, 1, "tina")
    queue.add(mine, person("tech"), any_bench=False)
    entry = queue.add(theirs, person("tina"), any_bench=False)
    with pytest.raises(PermissionError, match="tina's"):
        queue.remove(entry, person("tech"))
    with pytest.raises(MoveError):
        queue.move(entry, 1, person("tina"))  # past tech's
    queue.move(entry, 1, person("boss", "admin"))
    assert [e["run_id"] for e in queue.entries()] == [theirs, mine]
    assert queue.remove(entry, person("tina")) == theirs
    with store.session() as s:
        run = s.get(Run, theirs)
        assert run is not None and run.status == "created"
    assert [e.split(":")[0] for e in _events(store, theirs)] == ["queued", "moved", "removed"]
