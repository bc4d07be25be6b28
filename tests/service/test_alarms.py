"""Alarm records from a run's alarm events (service/alarms.py), against a real store: opened,
replaced by a higher level, closed when the channel is back or the run ends; a critical one
holds its bench until acknowledged, once; a spike injected on the twin's wire makes one."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from sqlalchemy import select

from tests.plans import SHORT
from tests.store.conftest import add_benches, new_run
from trackbench.contracts.events import Event, EventKind
from trackbench.service import alarms
from trackbench.store.db import Store, upgrade
from trackbench.store.models import AlarmRow
from trackbench.worker.run import BenchRun
from trackbench.worker.safety import CRITICAL, OK, WARNING, AlarmChange, Limit, default_limits
from trackbench.worker.settings import LoopSettings

LIMIT = Limit("overspeed", "speed_rpm", 1700.0, 1900.0, 0.05, "rpm")


def alarm(t_s: float, side: str, level: int, value: float) -> Event:
    change = AlarmChange(LIMIT, side, level, value)
    return Event(t_s, EventKind.ALARM, LIMIT.name, change.describe(), value)


@pytest.fixture
def run(database_url: str) -> Iterator[tuple[Store, int, int]]:
    """A bench and a run of it, on each backend."""
    upgrade(database_url)
    store = Store(database_url)
    bench = add_benches(store)[0]
    yield store, bench, new_run(store, bench)
    store.close()


def _rows(store: Store) -> list[tuple[str, str, float, float | None]]:
    with store.session() as s:
        found = s.scalars(select(AlarmRow).order_by(AlarmRow.id))
        return [(a.channel, a.level, a.start_t_s, a.end_t_s) for a in found]


def test_a_warning_that_turns_critical_is_two_records_and_back_to_normal_ends_it(run):
    store, bench, run_id = run
    events = [
        alarm(1.0, "left", WARNING, 1750.0),
        Event(1.2, EventKind.STEP, "brake", "brake at 1 MPa"),
        alarm(1.5, "left", CRITICAL, 1950.0),
        alarm(1.6, "right", WARNING, 1720.0),
        alarm(2.0, "left", OK, 1500.0),
    ]
    with store.session() as s:
        alarms.record(s, run_id, bench, events, (LIMIT,))
    assert _rows(store) == [
        ("speed_rpm_left", "warning", 1.0, 1.5),
        ("speed_rpm_left", "critical", 1.5, 2.0),
        ("speed_rpm_right", "warning", 1.6, None),
    ]
    with store.session() as s:
        critical = s.scalars(select(AlarmRow).where(AlarmRow.level == "critical")).one()
        assert (critical.value, critical.bound, critical.unit) == (1950.0, 1900.0, "rpm")
        alarms.close(s, run_id, 3.0)  # the run's end
    assert _rows(store)[-1] == ("speed_rpm_right", "warning", 1.6, 3.0)


def test_a_critical_alarm_holds_its_bench_until_acknowledged_once(run):
    store, bench, run_id = run
    with store.session() as s:
        alarms.record(s, run_id, bench, [alarm(1.0, "right", WARNING, 1750.0)], (LIMIT,))
        assert alarms.blocking(s, bench) is None  # a warning holds nothing
        alarms.record(s, run_id, bench, [alarm(1.5, "right", CRITICAL, 1990.0)], (LIMIT,))
        held = alarms.blocking(s, bench)
        assert held is not None and held.level == "critical"
        sentence = alarms.blocking_sentence("bench-0", held)
        assert "overspeed (speed_rpm_right beyond 1900 rpm) at 1.50 s of run" in sentence
        assert f"POST /api/v1/alarms/{held.id}/ack" in sentence
        held_id = held.id
    with store.session() as s:
        acked = alarms.acknowledge(s, held_id, "tech", "overspeed sensor checked")
        assert acked.acked_by == "tech" and acked.acked_at is not None
    with store.session() as s:
        assert alarms.blocking(s, bench) is None
        with pytest.raises(alarms.AcknowledgedError, match="acknowledged by tech"):
            alarms.acknowledge(s, held_id, "tina", "again")
        with pytest.raises(KeyError):
            alarms.acknowledge(s, 10**6, "tina", "none")


@pytest.mark.system
def test_a_spike_injected_on_the_twin_is_a_critical_record_that_holds_the_bench(run, twin):
    """The whole chain from the wire: a twin whose left brake torque meter spikes by 9.9 kN·m
    for 0.2 s (beyond the critical limit's 20 ms delay) ends the run; its events make the
    critical record that refuses the bench's next launch."""
    store, bench, run_id = run
    spike = "kind=spike,target=BrakeTorqueLeft,at=1.0,duration=0.2,value=9900"
    settings = LoopSettings(pace="max")
    result = BenchRun(SHORT, settings, twin("--fault", spike).config).collect()
    assert result.outcome == "aborted"
    assert [e.cause for e in result.events if e.kind == "safe_state"] == ["critical_limit"]
    with store.session() as s:
        alarms.record(s, run_id, bench, result.events, default_limits(settings.bench))
        held = alarms.blocking(s, bench)
        assert held is not None
        assert (held.name, held.channel) == ("brake_over_torque", "brake_torque_nm_left")
        assert held.value is not None and held.value > held.bound > 9000.0
        assert 1.0 <= held.start_t_s <= 1.2
