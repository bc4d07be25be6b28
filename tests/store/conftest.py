"""A migrated database per test on each backend (SQLite and PostgreSQL, `database_url`), a
SQLite file for what only SQLite has (its pragmas, its file), and the rows a run needs."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from trackbench.contracts.channels import CHANNELS
from trackbench.store.db import Store, sqlite_url, upgrade
from trackbench.store.models import BenchRow, Run, VehicleVersion


@pytest.fixture
def url(database_url: str) -> str:
    upgrade(database_url)
    return database_url


@pytest.fixture
def sqlite_file(tmp_path: Path) -> str:
    """The URL of a migrated SQLite file, `tmp_path / "trackbench.db"`."""
    url = sqlite_url(tmp_path)
    upgrade(url)
    return url


@pytest.fixture
def store(url: str) -> Iterator[Store]:
    store = Store(url)
    yield store
    store.close()


@pytest.fixture
def sqlite_store(sqlite_file: str) -> Iterator[Store]:
    store = Store(sqlite_file)
    yield store
    store.close()


@pytest.fixture
def bench_ids(store: Store) -> list[int]:
    return add_benches(store)


def add_benches(store: Store) -> list[int]:
    """Three benches and one vehicle version."""
    with store.session() as session:
        benches = [BenchRow(name=f"bench-{k}", bus="interface=virtual") for k in range(3)]
        session.add_all([*benches, VehicleVersion(name="tracked", version=1, parameters={})])
        session.flush()
        return [b.id for b in benches]


def new_run(store: Store, bench_id: int, **fields: object) -> int:
    with store.session() as session:
        run = Run(bench_id=bench_id, vehicle_id=1, plan_name="p", plan={"steps": []}, **fields)
        session.add(run)
        session.flush()
        return run.id


def chunk(t0_s: float, samples: int = 100, period_s: float = 0.01, seed: int = 0) -> np.ndarray:
    """`samples` rows from `t0_s`: time in column 0, noise in the others."""
    rows = np.random.default_rng(seed).normal(size=(samples, len(CHANNELS)))
    rows[:, 0] = t0_s + period_s * np.arange(samples)
    return rows
