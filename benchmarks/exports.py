"""Exports in bounded memory (issue 15): a run-hour of samples exported as CSV and MDF4 and
compared eight times over by the real service, its resident set sampled meanwhile.

The run is written straight into a database file before the service starts on it (the
recorder's chunks of benchmarks/store.py: 3.6 M samples, ≈ 750 MB of float64); the export is
read as a stream and dropped. Before issue 15 the export held the whole run as Python
lists (≈ 8 GB per run-hour).
"""

from __future__ import annotations

import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

from tests.server import Service, rss_mb

from benchmarks.report import Figure
from benchmarks.store import stored_run

RUN_S = 3600  # issue 15: a 1 h run
SAMPLE_EVERY_S = 0.2
COMPARED = 8  # the API's most runs in one compare (the dashboard's three channels, 1000 points)


def export_memory() -> Iterator[Figure]:
    with tempfile.TemporaryDirectory() as folder:
        data_dir = Path(folder)
        run_id = stored_run(data_dir, RUN_S, seed=15)
        service = Service(data_dir).start()
        try:
            compare = "&".join([f"ids={run_id}"] * COMPARED)
            for what, path in (
                ("CSV export", f"/runs/{run_id}/export.csv"),
                ("MDF4 export", f"/runs/{run_id}/export.mf4"),
                (f"compared {COMPARED} times over", f"/runs/compare?{compare}"),
            ):
                yield _growth(service, what, path)
        finally:
            service.close()


def _growth(service: Service, what: str, path: str) -> Figure:
    """The service's resident set while one GET of `path` is read as a stream and dropped."""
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
            admin.stream("GET", f"/api/v1{path}", timeout=900) as r,
        ):
            r.raise_for_status()
            for part in r.iter_bytes():
                size += len(part)
    finally:
        done.set()
        sampler.join()
    seconds = time.perf_counter() - started
    return Figure(
        f"1 h run, {what}: the service's memory growth, peak",
        max(peak) - before,
        "MB",
        100.0,
        note=f"{size / 1e6:.0f} MB out in {seconds:.0f} s ({size / 1e6 / seconds:.0f} MB/s); "
        f"RSS {before:.0f} MB before, sampled every {SAMPLE_EVERY_S:g} s",
    )


def figures() -> Iterator[Figure]:
    yield from export_memory()
