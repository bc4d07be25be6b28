"""The store (issues 5 and 17): sample ingest and run-list latency at 10 000 runs, on SQLite (the
embedded default) and on PostgreSQL (a lab's; a throwaway cluster, tests/postgres.py)."""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
from sqlalchemy import insert, text
from tests.postgres import Cluster, server_bin

from benchmarks.report import Figure
from trackbench.contracts.channels import CHANNELS, COLUMN
from trackbench.store.db import Store, sqlite_url, upgrade
from trackbench.store.models import BenchRow, Run, VehicleVersion
from trackbench.store.queries import append_chunk, list_runs

RATE_HZ = 1000  # the loop's rate: what one live run produces
CHUNK = 1000
INGEST_S = 120  # seconds of samples ingested
RUNS = 10_000
REPEATS = 300
ROADS = ("horizontal", "longitudinal", "lateral")


def _recorded_second(k: int, rng: np.random.Generator) -> np.ndarray:
    """Second `k` of a run as the recorder fills it: noisy measured channels, slow ones, and the
    model's channels NaN between stops (one stop every 10 s, 6 s long)."""
    t = k + np.arange(CHUNK) / RATE_HZ
    rows = rng.normal(0.0, 1.0, (CHUNK, len(CHANNELS)))
    braking = (t % 10) < 6
    speed = np.where(braking, 1500 * (1 - (t % 10) / 6), 1500.0)
    rows[:, COLUMN["t_s"]] = t
    rows[:, COLUMN["step"]] = 3 * (k // 10) + 1
    for side in ("left", "right"):
        rows[:, COLUMN[f"speed_rpm_{side}"]] += speed
        rows[:, COLUMN[f"target_rpm_{side}"]] = speed
        rows[:, COLUMN[f"brake_torque_nm_{side}"]] += np.where(braking, 3e3, 0.0)
        rows[:, COLUMN[f"pressure_cmd_mpa_{side}"]] = np.where(braking, 2.0, 0.0)
        rows[:, COLUMN[f"line_pressure_mpa_{side}"]] = np.where(
            braking, 2.0, 0.0
        ) + 0.01 * rng.normal(size=CHUNK)
        rows[:, COLUMN[f"disc_temp_c_{side}"]] = 40 + 0.5 * t + 0.05 * rng.normal(size=CHUNK)
    for name in ("chamber_torque_nm", "transfer_torque_nm", "radius_m"):
        rows[~braking, COLUMN[name]] = np.nan
    rows[:, COLUMN["loop_us"]] = rng.gamma(4.0, 10.0, CHUNK)
    return rows


def stored_run(data_dir: Path, seconds: int, seed: int) -> int:
    """A finished run of `seconds` of recorder-like samples in a fresh data directory (its bench
    and vehicle as the service names its defaults, so a service started on it uses them)."""
    url = sqlite_url(data_dir)
    upgrade(url)
    store = Store(url)
    rng = np.random.default_rng(seed)
    with store.session() as s:
        bench = BenchRow(name="bench-1", bus="interface=virtual")
        vehicle = VehicleVersion(name="paper-30t", version=1, parameters={})
        s.add_all([bench, vehicle])
        s.flush()
        run = Run(
            bench_id=bench.id,
            vehicle_id=vehicle.id,
            plan_name="synthetic",
            plan={},
            status="completed",
        )
        s.add(run)
        s.flush()
        run_id = run.id
    for k in range(seconds):
        with store.session() as s:
            append_chunk(s, run_id, k, _recorded_second(k, rng))
    store.close()
    return run_id


def _seeded(url: str) -> Store:
    """The empty database at `url` migrated, with four benches and one vehicle."""
    upgrade(url)
    store = Store(url)
    with store.session() as session:
        session.add_all([BenchRow(name=f"bench-{k}", bus="interface=virtual") for k in range(4)])
        session.add(VehicleVersion(name="tracked", version=1, parameters={}))
    return store


def _size_mb(store: Store) -> float:
    """What the database takes on disk: SQLite's file and its WAL, or PostgreSQL's database."""
    if store.engine.dialect.name == "sqlite":
        path = Path(store.engine.url.database or "")
        return sum(p.stat().st_size for p in path.parent.glob(f"{path.name}*")) / 1e6
    with store.session() as session:
        return float(session.scalar(text("SELECT pg_database_size(current_database())"))) / 1e6


def ingest(url: str, backend: str) -> Figure:
    """One transaction per 1000-sample chunk, as the live run writes them."""
    rng = np.random.default_rng(5)
    chunks = [_recorded_second(k, rng) for k in range(INGEST_S)]
    store = _seeded(url)
    try:
        with store.session() as session:
            run = Run(bench_id=1, vehicle_id=1, plan_name="paper", plan={}, status="running")
            session.add(run)
        start = time.perf_counter()
        for seq, rows in enumerate(chunks):
            with store.session() as session:
                append_chunk(session, run.id, seq, rows)
        seconds = time.perf_counter() - start
        disk_mb = _size_mb(store)
    finally:
        store.close()
    rate = INGEST_S * CHUNK / seconds
    raw_mb = INGEST_S * CHUNK * len(CHANNELS) * 8 / 1e6
    return Figure(
        f"ingest on {backend}: 1000-sample chunks, one commit each",
        rate / RATE_HZ,
        "×",
        10,
        better="higher",
        note=f"{rate:,.0f} samples/s of {len(CHANNELS)} channels, {INGEST_S} s of a 1 kHz run;"
        f" {raw_mb:.0f} MB raw → {disk_mb:.0f} MB on disk",
    )


def _run_rows(rng: np.random.Generator) -> list[dict[str, object]]:
    """10 000 runs over two years: four benches, three operators, statuses and verdicts as a
    bench's history has them, each with its plan copy and nine stop results."""
    plan = {
        "name": "paper",
        "steps": [
            {"kind": "brake", "pressure_mpa": p, "until_rpm": 0.0, "road": {"kind": road}}
            for road in ROADS
            for p in (1.0, 2.0, 3.0)
        ],
    }
    results = [{"stop": k, "e_max": 0.03, "verdict": "pass"} for k in range(9)]
    start = datetime(2024, 1, 1, tzinfo=UTC)
    rows = []
    for k in range(RUNS):
        status = rng.choice(["completed", "completed", "completed", "aborted", "failed"])
        roads = rng.choice(ROADS, size=rng.integers(1, 4), replace=False)
        rows.append(
            {
                "kind": "dry_run" if rng.random() < 0.1 else "bench",
                "bench_id": int(rng.integers(1, 5)),
                "vehicle_id": 1,
                "plan_name": "paper",
                "plan": plan,
                "roads": "," + ",".join(sorted(roads)) + ",",
                "status": str(status),
                "operator": str(rng.choice(["ana", "ben", "chen"])),
                "created_at": start + timedelta(minutes=105 * k + int(rng.integers(0, 60))),
                "verdict": str(rng.choice(["pass", "fail"])) if status == "completed" else None,
                "samples": 120_000,
                "results": results,
            }
        )
    return rows


def run_list(url: str, backend: str) -> Iterator[Figure]:
    store = _seeded(url)
    try:
        with store.session() as session:
            session.execute(insert(Run), _run_rows(np.random.default_rng(7)))
        if store.engine.dialect.name == "postgresql":
            # two years of runs have been vacuumed and analysed by autovacuum many times; a bulk
            # load just now has neither statistics nor a visibility map (count(*) reads the heap)
            with store.engine.connect().execution_options(isolation_level="AUTOCOMMIT") as c:
                c.execute(text("VACUUM ANALYZE runs"))
        for label, filters in (
            ("unfiltered", {}),
            ("one bench", {"bench_id": 2}),
            ("one road (no index)", {"road": "lateral"}),
        ):
            with store.session() as session:
                list_runs(session, limit=50, **filters)  # warm: statements compiled and cached
            times = []
            for _ in range(REPEATS):
                start = time.perf_counter()
                with store.session() as session:  # a session per request, as the API has
                    page, total = list_runs(session, limit=50, **filters)
                times.append(time.perf_counter() - start)
            assert len(page) == 50 and total > 50
            ms = 1e3 * np.array(times)
            yield Figure(
                f"list_runs p99 on {backend}, 10^4 runs: {label}",
                float(np.percentile(ms, 99)),
                "ms",
                50,
                note=f"50 of {total}; median {statistics.median(ms):.2f} ms, {REPEATS} calls",
            )
    finally:
        store.close()


@contextmanager
def _sqlite() -> Iterator[str]:
    with tempfile.TemporaryDirectory(prefix="trackbench-bench-") as directory:
        yield sqlite_url(Path(directory))


def figures() -> Iterator[Figure]:
    bin_dir = server_bin()
    if bin_dir is None:
        raise RuntimeError("PostgreSQL's server is not installed: `make bench` installs it")
    cluster = Cluster(bin_dir)
    databases: tuple[tuple[str, Callable[[], AbstractContextManager[str]]], ...] = (
        ("SQLite", _sqlite),
        ("PostgreSQL", cluster.database),
    )
    try:
        for backend, database in databases:
            with database() as url:
                yield ingest(url, backend)
            with database() as url:
                yield from run_list(url, backend)
    finally:
        cluster.stop()
