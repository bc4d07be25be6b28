"""The data directory's disk, for real: a small tmpfs under the service. A launch the disk has no
room for is refused with the figures; a disk that fills mid-run ends the run `failed`, its cause
recorded, the bench in its safe state (e-stopped). Mounting needs root, as CI has."""

from __future__ import annotations

import contextlib
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.api.helpers import create, launch, wait_until
from tests.api.test_estop import RESET, fault_estop, latch
from tests.server import Service, running_service

pytestmark = pytest.mark.system

SIZE_MB = 64  # room for stop 1's worst case (≈ 48 MB), not for the paper plan's (≈ 380 MB)


@pytest.fixture(scope="module")
def small_disk(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    where = tmp_path_factory.mktemp("small-disk")
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={SIZE_MB}m", "tmpfs", str(where)],
        capture_output=True,
        text=True,
        check=False,
    )
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


@pytest.fixture(scope="module")
def service_on_it(small_disk: Path) -> Iterator[Service]:
    with running_service(small_disk / "data") as running:
        yield running


def fill(path: Path) -> None:
    """Write zeros into `path` until the disk is full."""
    with path.open("wb") as f:
        block = b"\0" * (1 << 20)
        with contextlib.suppress(OSError):
            while True:
                f.write(block)
                f.flush()
    with contextlib.suppress(OSError), path.open("ab") as f:  # the last partial blocks
        for _ in range(1 << 12):
            f.write(b"\0" * 4096)
            f.flush()


def test_a_launch_the_disk_has_no_room_for_is_refused_with_the_figures(service_on_it):
    with service_on_it.client("tech") as tech:
        run_id = create(tech, plan="paper")
        refused = tech.post(f"/api/v1/runs/{run_id}/launch")
        assert refused.status_code == 409, refused.text
        detail = refused.json()["detail"]
        assert "MB free; this plan may record up to" in detail
        assert tech.get(f"/api/v1/runs/{run_id}").json()["status"] == "created"


def test_a_disk_that_fills_mid_run_ends_it_failed_in_the_safe_state(service_on_it, small_disk):
    ballast = small_disk / "ballast"
    with service_on_it.client("tech") as tech:
        run_id = launch(tech, plan="paper", stops=[1])
        wait_until(tech, run_id, lambda r: r["samples"] > 2000)
        fill(ballast)
        try:
            run = wait_until(tech, run_id, lambda r: r["status"] != "running", timeout_s=90)
            assert run["status"] == "failed" and "store failed" in run["outcome_detail"]
            events = tech.get(f"/api/v1/runs/{run_id}/events").json()
            service = [e for e in events if e["kind"] == "service"]
            assert [e["cause"] for e in service] == ["store_failed"]
            # the worker's own safe state is on record too: the service presses the bench's
            # e-stop first, then orders the worker's; whichever the worker sees first is its cause
            safe = [e["cause"] for e in events if e["kind"] == "safe_state"]
            assert safe in (["operator"], ["bench_estop"])
            assert latch(tech)["latched"] and fault_estop(service_on_it) == 1
        finally:
            ballast.unlink()
        assert tech.post("/api/v1/benches/1/estop/reset", json=RESET).status_code == 200
