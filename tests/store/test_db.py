"""Connections: WAL and foreign keys on every one; a failed or killed write leaves nothing half."""

from __future__ import annotations

import subprocess
import sys
from datetime import UTC, datetime, timedelta, timezone

import pytest
from sqlalchemy import func, select, text
from sqlalchemy.exc import IntegrityError

from tests.store.conftest import chunk, new_run
from trackbench.store.models import BenchRow, ChunkRow, Run
from trackbench.store.queries import append_chunk
from trackbench.store.samples import read_samples


def _pragmas(connection) -> tuple[str, int, int]:
    return (
        connection.execute(text("PRAGMA journal_mode")).scalar(),
        connection.execute(text("PRAGMA foreign_keys")).scalar(),
        connection.execute(text("PRAGMA synchronous")).scalar(),
    )


def test_every_connection_has_wal_and_foreign_keys(sqlite_store):
    store = sqlite_store
    connections = [store.engine.connect() for _ in range(3)]  # held at once: three DBAPI ones
    try:
        raw = {id(c.connection.dbapi_connection) for c in connections}
        assert len(raw) == 3
        assert [_pragmas(c) for c in connections] == [("wal", 1, 1)] * 3  # 1 is NORMAL
    finally:
        for connection in connections:
            connection.close()
    store.engine.dispose()  # new connections after a pool reset get them too
    with store.session() as session:
        assert _pragmas(session.connection()) == ("wal", 1, 1)


def test_foreign_keys_are_enforced(store, bench_ids):
    with pytest.raises(IntegrityError, match=r"(?i)foreign key"), store.session() as session:
        append_chunk(session, 999, 0, chunk(0.0))
        session.flush()


def test_deleting_a_run_deletes_its_chunks(store, bench_ids):
    run_id = new_run(store, bench_ids[0])
    with store.session() as session:
        append_chunk(session, run_id, 0, chunk(0.0))
    with store.session() as session:
        session.delete(session.get(Run, run_id))
    with store.session() as session:
        assert session.scalar(select(func.count()).select_from(ChunkRow)) == 0


def test_an_error_inside_a_session_writes_nothing(store, bench_ids):
    run_id = new_run(store, bench_ids[0])
    with store.session() as session:
        append_chunk(session, run_id, 0, chunk(0.0))
    with pytest.raises(RuntimeError, match="worker died"), store.session() as session:
        append_chunk(session, run_id, 1, chunk(1.0))
        session.flush()  # the chunk and the count are in the file's WAL, uncommitted
        raise RuntimeError("worker died")
    with store.session() as session:
        assert [c.seq for c in session.scalars(select(ChunkRow))] == [0]
        assert session.get(Run, run_id).samples == 100
        assert len(read_samples(session, run_id)) == 100


CRASH = """
import os, sys
import numpy as np
from trackbench.store.db import Store
from trackbench.store.queries import append_chunk
from trackbench.contracts.channels import CHANNELS
store = Store(sys.argv[1])
rows = np.zeros((100, len(CHANNELS)))
rows[:, 0] = 1.0 + 0.01 * np.arange(100)
with store.session() as session:
    append_chunk(session, int(sys.argv[2]), 1, rows)
    session.flush()
    os._exit(3)  # killed mid-transaction: no rollback, no close
"""


@pytest.mark.system
def test_a_process_killed_mid_write_leaves_the_committed_chunks(store, url, bench_ids):
    run_id = new_run(store, bench_ids[0])
    with store.session() as session:
        append_chunk(session, run_id, 0, chunk(0.0))
    crashed = subprocess.run(
        [sys.executable, "-c", CRASH, url, str(run_id)],
        check=False,
        capture_output=True,
        timeout=60,
    )
    assert crashed.returncode == 3, crashed.stderr
    store.engine.dispose()
    with store.session() as session:
        if store.engine.dialect.name == "sqlite":
            assert session.execute(text("PRAGMA integrity_check")).scalar() == "ok"
        assert [c.seq for c in session.scalars(select(ChunkRow))] == [0]
        assert session.get(Run, run_id).samples == 100
        # and the file takes the next chunk as usual
        append_chunk(session, run_id, 1, chunk(1.0))
    with store.session() as session:
        assert session.get(Run, run_id).samples == 200


def test_datetimes_come_back_aware_in_utc(store):
    """SQLite keeps no offset; UtcDateTime stores the instant and gives it back as UTC."""
    local = datetime(2025, 3, 1, 12, 0, tzinfo=timezone(timedelta(hours=2)))
    with store.session() as session:
        session.add(BenchRow(name="b", bus="", created_at=local))
        fresh = BenchRow(name="c", bus="")
        session.add(fresh)
    with store.session() as session:
        stored = session.scalar(select(BenchRow).where(BenchRow.name == "b"))
        assert stored.created_at == local
        assert stored.created_at.tzinfo is UTC
        assert stored.created_at.hour == 10
        reloaded = session.scalar(select(BenchRow).where(BenchRow.name == "c"))
        assert reloaded.created_at == fresh.created_at  # aware both: comparable
        raw = session.execute(text("SELECT created_at FROM benches WHERE name = 'b'")).scalar()
        # SQLite keeps the UTC wall clock as text; PostgreSQL a timestamptz, the same instant
        assert raw == ("2025-03-01 10:00:00.000000" if store.url.startswith("sqlite") else local)
