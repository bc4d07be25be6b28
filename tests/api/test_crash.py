"""Killing the API mid-run loses no committed chunk; at restart the run is marked interrupted and
its data are kept. The twin and the worker leave with the killed service (no orphans)."""

from __future__ import annotations

import pytest

from tests.api.helpers import launch, wait_until
from tests.plans import short_body
from tests.server import Service

pytestmark = pytest.mark.system


def test_a_killed_service_keeps_the_committed_chunks_and_marks_the_run_interrupted(tmp_path):
    service = Service(tmp_path).start()
    try:
        with service.client("admin") as admin:
            run_id = launch(admin, plan="paper", stops=[1])
            committed = wait_until(admin, run_id, lambda r: r["samples"] >= 4000)
            stored = admin.get(f"/api/v1/runs/{run_id}/data", params={"channels": "speed_rpm_left"})
            on_disk = stored.json()["samples"]  # what the store had committed before the kill
        assert on_disk >= 3000 and committed["status"] == "running"
        service.kill()  # SIGKILL: no shutdown handler runs; waits until twin and worker are gone
    finally:
        service.close()
    restarted = Service(tmp_path).start()
    try:
        assert "runs marked interrupted" in restarted.output()
        with restarted.client("admin") as admin:
            run = admin.get(f"/api/v1/runs/{run_id}").json()
            assert run["status"] == "interrupted" and run["ended_at"] is not None
            assert run["samples"] >= on_disk
            data = admin.get(f"/api/v1/runs/{run_id}/data", params={"channels": "speed_rpm_left"})
            assert data.json()["samples"] == run["samples"]
            t = data.json()["t_s"]
            assert t == sorted(t) and t[0] == 0.0
            events = admin.get(f"/api/v1/runs/{run_id}/events").json()
            assert events[-1]["cause"] == "interrupted" and events[-1]["t_s"] >= t[-1] - 1e-9
            report = admin.get(f"/api/v1/runs/{run_id}/report")
            assert report.status_code == 200 and report.json()["run"]["status"] == "interrupted"
            # the bench is free again: a new run starts and completes
            again = launch(admin, plan=short_body(), pace="max")
            done = wait_until(admin, again, lambda r: r["status"] not in ("created", "running"))
            assert done["status"] == "completed", done
    finally:
        restarted.close()
