"""Exports in bounded memory (issue 15): a run-hour of samples exported as CSV by the real
service, its resident set sampled meanwhile.

The run is written straight into the service's database file (the recorder's chunks of
benchmarks/store.py: 3.6 M samples, ≈ 750 MB of float64) between two starts of the service; the
export is read as a stream and dropped. Before issue 15 the export held the whole run as Python
lists (≈ 8 GB per run-hour).
"""

from __future__ import annotations

import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from tests.server import Service, rss_mb

from benchmarks.report import Figure
from benchmarks.store import _recorded_second
from trackbench.store.db import Store, sqlite_url
from trackbench.store.models import BenchRow, Run, VehicleVersion
from trackbench.store.queries import append_chunk

RUN_S = 3600  # issue 15: a 1 h run
SAMPLE_EVERY_S = 0.2


def _write_run(data_dir: Path) -> int:
    """A completed run of RUN_S seconds in the service's own database; its id."""
    store = Store(sqlite_url(data_dir))
    rng = np.random.default_rng(15)
    with store.session() as s:
        bench = s.query(BenchRow).first()
        vehicle = s.query(VehicleVersion).first()
        assert bench is not None and vehicle is not None
        run = Run(
            bench_id=bench.id,
            vehicle_id=vehicle.id,
            plan_name="hour",
            plan={"name": "hour", "steps": []},
            status="completed",
            operator="admin",
        )
        s.add(run)
        s.flush()
        run_id = run.id
    for second in range(RUN_S):
        with store.session() as s:
            append_chunk(s, run_id, second, _recorded_second(second, rng))
    store.close()
    return run_id


def export_memory() -> Iterator[Figure]:
    with tempfile.TemporaryDirectory() as folder:
        data_dir = Path(folder) / "service"
        Service(data_dir).start().close()  # migrated, with its admin, bench and vehicle
        run_id = _write_run(data_dir)
        service = Service(data_dir).start()
        try:
            assert service.proc is not None
            pid = service.proc.pid
            before = rss_mb(pid)
            peak, done = [before], threading.Event()

            def sample() -> None:
                while not done.wait(SAMPLE_EVERY_S):
                    peak.append(rss_mb(pid))

            sampler = threading.Thread(target=sample)
            sampler.start()
            started, size = time.perf_counter(), 0
            try:
                with (
                    service.client("admin") as admin,
                    admin.stream("GET", f"/api/v1/runs/{run_id}/export.csv", timeout=600) as r,
                ):
                    r.raise_for_status()
                    for part in r.iter_bytes():
                        size += len(part)
            finally:
                done.set()
                sampler.join()
            seconds = time.perf_counter() - started
        finally:
            service.close()
    yield Figure(
        "CSV export of a 1 h run: the service's memory growth, peak",
        max(peak) - before,
        "MB",
        100.0,
        note=f"{size / 1e9:.2f} GB of CSV in {seconds:.0f} s ({size / 1e6 / seconds:.0f} MB/s); "
        f"RSS {before:.0f} MB before, sampled every {SAMPLE_EVERY_S:g} s",
    )


def figures() -> Iterator[Figure]:
    yield from export_memory()
