"""The run list (filters, order, pages, total, its query plans) and the restart clean-up."""

from __future__ import annotations

import itertools
import re
from datetime import UTC, datetime, timedelta, timezone

import numpy as np
import pytest
from sqlalchemy import event, insert, select

from tests.store.conftest import add_benches, chunk, new_run
from trackbench.store.models import ChunkRow, EventRow, Run, utcnow
from trackbench.store.queries import append_chunk, list_runs, mark_interrupted
from trackbench.store.samples import read_samples

T0 = datetime(2025, 1, 1, tzinfo=UTC)
ROADS = (",horizontal,", ",horizontal,lateral,", ",longitudinal,", "", ",hori_ontal,")


@pytest.fixture
def runs(store, bench_ids) -> list[dict]:
    """40 runs, varied on every filtered column; runs 11 and 12 share a created_at."""
    rows = []
    for k in range(40):
        rows.append(
            {
                "id": k + 1,
                "kind": "dry_run" if k % 7 == 0 else "bench",
                "bench_id": bench_ids[k % 3],
                "vehicle_id": 1,
                "plan_name": "paper",
                "plan": {},
                "roads": ROADS[k % len(ROADS)],
                "status": ("completed", "failed", "aborted", "running")[k % 4],
                "verdict": (None, "pass", "fail")[k % 3],
                "operator": ("ana", "ben")[k % 2],
                "created_at": T0 + timedelta(hours=k if k != 11 else 10),
            }
        )
    with store.session() as session:
        session.execute(insert(Run), rows)
    return rows


def _expected(runs: list[dict], **match: object) -> list[int]:
    """The oracle: filter in Python, newest first, ties by id."""
    chosen = [r for r in runs if all(r[key] == value for key, value in match.items())]
    return [r["id"] for r in sorted(chosen, key=lambda r: (r["created_at"], r["id"]), reverse=True)]


def _ids(store, **filters: object) -> tuple[list[int], int]:
    with store.session() as session:
        page, total = list_runs(session, **filters)
        return [r.id for r in page], total


def test_unfiltered_newest_first_with_ties_by_id(store, runs):
    ids, total = _ids(store)
    assert total == 40
    assert ids == _expected(runs)
    assert ids[:2] == [40, 39]
    assert ids.index(12) < ids.index(11) < ids.index(10)  # 10 and 11 share a time


@pytest.mark.parametrize(
    "field, values",
    [
        ("status", ("completed", "running", "interrupted")),
        ("verdict", ("pass", "fail")),
        ("operator", ("ana", "ben", "nobody")),
        ("kind", ("bench", "dry_run")),
    ],
)
def test_each_filter_matches_the_oracle(store, runs, field, values):
    for value in values:
        ids, total = _ids(store, **{field: value})
        expected = _expected(runs, **{field: value})
        assert ids == expected
        assert total == len(expected)


def test_bench_filter_and_combinations(store, runs, bench_ids):
    for bench_id, status in itertools.product(bench_ids, ("completed", "failed")):
        ids, total = _ids(store, bench_id=bench_id, status=status)
        expected = _expected(runs, bench_id=bench_id, status=status)
        assert (ids, total) == (expected, len(expected))
        assert expected  # the data has every combination


def test_road_matches_a_whole_name_in_the_list(store, runs):
    def with_road(road: str) -> list[int]:
        return [r["id"] for r in runs if f",{road}," in r["roads"]]

    for road in ("horizontal", "lateral", "longitudinal"):
        ids, total = _ids(store, road=road)
        assert sorted(ids) == sorted(with_road(road)) and total == len(ids) > 0
    assert _ids(store, road="lat") == ([], 0)  # no partial names
    assert sorted(_ids(store, road="hori_ontal")[0]) == sorted(with_road("hori_ontal"))  # `_`
    assert _ids(store, road="%") == ([], 0)  # literal, not a wildcard


def test_since_inclusive_until_exclusive_in_any_time_zone(store, runs):
    since, until = T0 + timedelta(hours=5), T0 + timedelta(hours=9)
    ids, total = _ids(store, since=since, until=until)
    assert ids == [9, 8, 7, 6] and total == 4
    cet = timezone(timedelta(hours=1))
    assert _ids(store, since=since.astimezone(cet), until=until.astimezone(cet)) == (ids, total)
    ids, _ = _ids(store, since=T0 + timedelta(hours=30), operator="ana")
    assert ids == [r for r in _expected(runs, operator="ana") if r >= 31]


def test_pages_cover_the_list_once_and_total_is_of_all(store, runs):
    expected = _expected(runs, operator="ben")
    seen = []
    for offset in range(0, 30, 7):
        ids, total = _ids(store, operator="ben", limit=7, offset=offset)
        assert total == len(expected) == 20
        seen += ids
    assert seen == expected
    assert _ids(store, limit=5, offset=100) == ([], 40)


def test_mark_interrupted_keeps_chunks_and_adds_an_event_per_run(store, bench_ids):
    with_chunks = new_run(store, bench_ids[0], status="running")
    without = new_run(store, bench_ids[1], status="running")
    done = new_run(store, bench_ids[0], status="completed")
    with store.session() as session:
        for seq in range(3):
            append_chunk(session, with_chunks, seq, chunk(float(seq)))
    before = utcnow()
    with store.session() as session:
        assert mark_interrupted(session, "service restarted") == [with_chunks, without]
    with store.session() as session:
        runs = {r.id: r for r in session.scalars(select(Run))}
        assert [runs[i].status for i in (with_chunks, without, done)] == [
            "interrupted",
            "interrupted",
            "completed",
        ]
        assert before <= runs[with_chunks].ended_at <= utcnow()
        assert runs[done].ended_at is None
        events = session.scalars(select(EventRow).order_by(EventRow.run_id)).all()
        assert [(e.run_id, e.kind, e.cause, e.detail) for e in events] == [
            (with_chunks, "service", "interrupted", "service restarted"),
            (without, "service", "interrupted", "service restarted"),
        ]
        assert events[0].t_s == pytest.approx(2.99) and events[1].t_s == 0.0
        assert len(session.scalars(select(ChunkRow)).all()) == 3
        data = read_samples(session, with_chunks)
        assert len(data) == runs[with_chunks].samples == 300
        assert np.array_equal(data[:, 0], np.concatenate([chunk(float(s))[:, 0] for s in range(3)]))
    with store.session() as session:
        assert mark_interrupted(session, "again") == []


def _plans(store, **filters: object) -> list[list[str]]:
    """EXPLAIN QUERY PLAN of each statement list_runs sends."""
    sent: list[tuple[str, object]] = []

    def capture(_conn, _cursor, statement, parameters, _context, _many):
        sent.append((statement, parameters))

    event.listen(store.engine, "before_cursor_execute", capture)
    try:
        with store.session() as session:
            list_runs(session, **filters)
    finally:
        event.remove(store.engine, "before_cursor_execute", capture)
    with store.engine.connect() as connection:
        return [
            [row[-1] for row in connection.exec_driver_sql(f"EXPLAIN QUERY PLAN {s}", p)]
            for s, p in sent
        ]


def test_the_list_reads_an_index_in_order_at_10000_runs(sqlite_store):
    """SQLite's query plans; PostgreSQL's planner has its own (its latency: make bench)."""
    store = sqlite_store
    bench_ids = add_benches(store)
    rows = [
        {
            "bench_id": bench_ids[k % 3],
            "vehicle_id": 1,
            "plan_name": "paper",
            "plan": {},
            "status": ("completed", "failed")[k % 2],
            "created_at": T0 + timedelta(minutes=k),
        }
        for k in range(10_000)
    ]
    with store.session() as session:
        session.execute(insert(Run), rows)
    for filters, index in (
        ({}, "ix_runs_created"),
        ({"bench_id": bench_ids[1]}, "ix_runs_bench_created"),
        ({"status": "failed"}, "ix_runs_status_created"),
    ):
        count, page = _plans(store, **filters)
        for plan in (count, page):
            assert len(plan) == 1, (filters, plan)  # one index, no second pass or sort
            assert re.fullmatch(rf"(SCAN|SEARCH) runs USING (COVERING )?INDEX {index}\b.*", plan[0])
        assert "COVERING" in count[0]  # the total counts index entries, no table rows
