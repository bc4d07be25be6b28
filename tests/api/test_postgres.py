"""The whole service on PostgreSQL (issue 17): `TRACKBENCH_DATABASE_URL=postgresql+psycopg://…`
runs the same migrations and the same code as the embedded SQLite file. A run through the real
server, its twin and worker lands in PostgreSQL, with its samples, events, report and export,
and is still there after the service restarts."""

from __future__ import annotations

import io

import numpy as np
import pytest

from tests.api.helpers import launch, wait_end
from tests.plans import short_body
from tests.server import Service
from trackbench.analysis.record import raw_sha256
from trackbench.contracts.channels import CHANNELS

pytestmark = pytest.mark.system

PLAN = {"plan": short_body(), "seed": 3}


def _csv(client, run_id: int) -> tuple[dict[str, str], np.ndarray]:  # type: ignore[no-untyped-def]
    lines = client.get(f"/api/v1/runs/{run_id}/export.csv").text.splitlines()
    comments = dict(line[2:].split(": ", 1) for line in lines if line.startswith("# "))
    body = [line for line in lines if not line.startswith("#")]
    assert tuple(body[0].split(",")) == CHANNELS
    return comments, np.loadtxt(io.StringIO("\n".join(body[1:])), delimiter=",", ndmin=2)


def test_a_run_on_postgresql_is_stored_whole_and_outlives_a_restart(postgres, tmp_path):
    with postgres.database() as url:
        env = {"TRACKBENCH_DATABASE_URL": url}
        service = Service(tmp_path, env=env).start()
        try:
            service.add_users()
            with service.client("tech") as tech:
                run_id = launch(tech, **PLAN)
                run = wait_end(tech, run_id)
                assert run["status"] == "completed", run
                assert run["samples"] > 1000
                events = tech.get(f"/api/v1/runs/{run_id}/events").json()
                assert {"step", "end"} <= {e["kind"] for e in events}
                report = tech.get(f"/api/v1/runs/{run_id}/report").json()
                comments, data = _csv(tech, run_id)
            assert data.shape == (run["samples"], len(CHANNELS))
            assert comments["raw_sha256"] == raw_sha256(data) == report["run"]["raw_sha256"]
        finally:
            service.close()
        assert not list(tmp_path.glob("*.db")), "no SQLite file beside a PostgreSQL URL"
        again = Service(tmp_path, env=env).start()
        try:
            with again.client("boss") as boss:
                assert boss.get(f"/api/v1/runs/{run_id}").json()["samples"] == run["samples"]
                assert _csv(boss, run_id)[0]["raw_sha256"] == comments["raw_sha256"]
        finally:
            again.close()
