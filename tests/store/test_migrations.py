"""Migrations: they build models.py's schema on an empty file, once, atomically."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import inspect, text
from sqlalchemy.exc import OperationalError

from tests.store.conftest import new_run
from trackbench.contracts.channels import CHANNELS
from trackbench.store.db import Store, alembic_config, make_engine, sqlite_url, upgrade
from trackbench.store.models import Base, BenchRow, VehicleVersion


def _schema(path: Path) -> list[tuple[str, str, str]]:
    with sqlite3.connect(path) as db:
        return db.execute("SELECT type, name, sql FROM sqlite_master ORDER BY name").fetchall()


def _diff(url: str) -> list[object]:
    engine = make_engine(url)
    try:
        with engine.connect() as connection:
            context = MigrationContext.configure(connection, opts={"compare_type": True})
            return list(compare_metadata(context, Base.metadata))
    finally:
        engine.dispose()


def test_an_empty_file_is_migrated_to_head_and_again_changes_nothing(tmp_path):
    url = sqlite_url(tmp_path)
    upgrade(url)
    path = tmp_path / "trackbench.db"
    tables = {name for kind, name, _ in _schema(path) if kind == "table"}
    assert tables == {*Base.metadata.tables, "alembic_version"}
    head = ScriptDirectory.from_config(alembic_config(url)).get_current_head()
    assert head == "0008"
    with sqlite3.connect(path) as db:
        assert db.execute("SELECT version_num FROM alembic_version").fetchall() == [(head,)]
        db.execute(
            "INSERT INTO benches (name, bus, axle, limits, created_at) VALUES ('b', '', "
            "'rigid', '{}', '2025-01-01 00:00:00.000000')"
        )
    before = _schema(path)
    upgrade(url)
    assert _schema(path) == before
    with sqlite3.connect(path) as db:
        assert db.execute("SELECT name FROM benches").fetchall() == [("b",)]


def test_tokens_made_before_expiry_expire_90_days_after_their_creation(tmp_path):
    """0003 (issue 15): an existing token gets its expiry, an open session its last use."""
    url = sqlite_url(tmp_path)
    command.upgrade(alembic_config(url), "0002")
    with sqlite3.connect(tmp_path / "trackbench.db") as db:
        db.execute(
            "INSERT INTO users (username, password_hash, role, active, created_at) VALUES "
            "('ana', 'x', 'admin', 1, '2026-01-01 00:00:00.000000')"
        )
        db.execute(
            "INSERT INTO api_tokens (name, token_hash, role, user_id, created_at, revoked) VALUES "
            "('ci', 'h', 'admin', 1, '2026-01-01 10:00:00.000000', 0)"
        )
        db.execute(
            "INSERT INTO sessions (token_hash, user_id, created_at, expires_at) VALUES "
            "('s', 1, '2026-02-01 10:00:00.000000', '2026-02-01 22:00:00.000000')"
        )
    upgrade(url)
    with sqlite3.connect(tmp_path / "trackbench.db") as db:
        (expires,) = db.execute("SELECT expires_at FROM api_tokens").fetchone()
        (seen,) = db.execute("SELECT last_seen_at FROM sessions").fetchone()
    assert expires.startswith("2026-04-01 10:00:00") and seen.startswith("2026-02-01 10:00:00")


def test_chunks_written_before_0004_get_the_names_of_their_channel_table(tmp_path):
    """0004 (issue 16): a chunk of the 26-channel table gets its names; a chunk of any other
    width gets none (and is refused when read, store/samples.py), rather than a wrong label."""
    url = sqlite_url(tmp_path)
    command.upgrade(alembic_config(url), "0003")
    store = Store(url)  # the run's rows are the same in 0003 and at head
    with store.session() as session:
        session.add_all(
            [BenchRow(name="b", bus=""), VehicleVersion(name="v", version=1, parameters={})]
        )
    new_run(store, 1)
    store.close()
    with sqlite3.connect(tmp_path / "trackbench.db") as db:
        for seq, channels in ((0, 26), (1, 20)):
            db.execute(
                "INSERT INTO chunks (run_id, seq, t0_s, t1_s, samples, channels, data) "
                "VALUES (1, ?, 0.0, 0.0, 0, ?, x'')",
                (seq, channels),
            )
    upgrade(url)
    with sqlite3.connect(tmp_path / "trackbench.db") as db:
        names = db.execute("SELECT channel_names FROM chunks ORDER BY seq").fetchall()
    assert names == [(",".join(CHANNELS),), (None,)]


def test_plans_stored_before_0008_become_their_own_version_1(database_url):
    """0008 (issue 18): each plan's body, author and time are its version 1, on each backend."""
    command.upgrade(alembic_config(database_url), "0007")
    engine = make_engine(database_url)
    try:
        with engine.begin() as db:
            db.execute(
                text(
                    "INSERT INTO plans (name, body, builtin, created_by, created_at) VALUES "
                    """('mine', '{"name": "mine", "steps": [{"kind": "brake"}]}', false, 'ana', """
                    "'2026-01-01 10:00:00')"
                )
            )
        upgrade(database_url)
        with engine.connect() as db:
            rows = db.execute(
                text("SELECT plan_id, version, body, created_by, created_at FROM plan_versions")
            ).fetchall()
    finally:
        engine.dispose()
    assert len(rows) == 1
    plan_id, version, body, by, at = rows[0]
    body = json.loads(body) if isinstance(body, str) else body  # SQLite's JSON is text
    assert (plan_id, version, body, by) == (
        1,
        1,
        {"name": "mine", "steps": [{"kind": "brake"}]},
        "ana",
    )
    assert str(at).startswith("2026-01-01 10:00:00")


def test_the_migrated_schema_is_models_py(url):
    assert _diff(url) == []


def test_the_comparison_would_see_a_difference(sqlite_file, tmp_path):
    """Guards the test above: a missing index does show up."""
    with sqlite3.connect(tmp_path / "trackbench.db") as db:
        db.execute("DROP INDEX ix_runs_bench_created")
    diff = _diff(sqlite_file)
    assert [(op, index.name) for op, index in diff] == [("add_index", "ix_runs_bench_created")]


def test_downgrade_to_base_and_up_again(url):
    command.downgrade(alembic_config(url), "base")
    engine = make_engine(url)
    assert set(inspect(engine).get_table_names()) == {"alembic_version"}
    engine.dispose()
    upgrade(url)
    assert _diff(url) == []


def test_a_failing_migration_leaves_the_file_as_it_was(tmp_path):
    """The upgrade is one transaction: no half-built schema for the next start to trip on."""
    path = tmp_path / "trackbench.db"
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE events (x)")  # the last table 0001 creates
    with pytest.raises(OperationalError, match="already exists"):
        upgrade(sqlite_url(tmp_path))
    assert [name for _, name, _ in _schema(path)] == ["events"]


def test_the_file_is_left_in_wal_mode(sqlite_file, tmp_path):
    with sqlite3.connect(tmp_path / "trackbench.db") as db:  # a plain connection, no pragmas
        assert db.execute("PRAGMA journal_mode").fetchone() == ("wal",)
