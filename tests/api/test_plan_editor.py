"""The plan editor's path over HTTP against a real service (issue 18): a plan built, a fault
named by its field, previewed by a dry run of the unsaved plan (its predicted torques and limit
hits), saved as version 1, edited and saved as version 2, diffed, and run on the twin to its
end, the run recording the version it ran."""

from __future__ import annotations

import pytest

from tests.api.helpers import create, launch, wait_end
from tests.plans import short_body

pytestmark = pytest.mark.system

API = "/api/v1"


def test_a_plan_built_previewed_saved_as_version_2_and_run(service):
    plan = {**short_body(), "name": "editor"}
    with service.client("tech") as tech:
        plan["steps"][1]["pressure_mpa"] = 11.0
        refused = tech.post(f"{API}/plans/validate", json=plan)
        assert refused.status_code == 422
        assert refused.json()["detail"][0]["loc"] == ["body", "steps[1]", "pressure_mpa"]
        plan["steps"][1]["pressure_mpa"] = 2.0
        assert tech.post(f"{API}/plans/validate", json=plan).status_code == 200
        assert tech.put(f"{API}/plans/editor", json=plan).json()["version"] == 1

        plan["steps"][1]["pressure_mpa"] = 3.0
        preview = wait_end(tech, launch(tech, plan=plan, dry_run=True))
        assert preview["kind"] == "dry_run" and preview["status"] == "completed", preview
        assert len(preview["results"]) == 1
        torques = tech.get(
            f"{API}/runs/{preview['id']}/data",
            params={"points": 100, "channels": "brake_torque_nm_left"},
        ).json()
        assert max(torques["channels"]["brake_torque_nm_left"]) > 1000.0  # it braked
        hits = tech.get(f"{API}/runs/{preview['id']}/events", params={"kind": "alarm"})
        assert hits.json() == []

        saved = tech.put(f"{API}/plans/editor", json=plan).json()
        assert saved["version"] == 2
        diff = tech.get(f"{API}/plans/editor/diff", params={"from": 1, "to": 2}).json()
        assert [(c["new_index"], c["fields"]) for c in diff["changes"]] == [
            (1, [{"field": "pressure_mpa", "old": 2.0, "new": 3.0}])
        ]

        run_id = create(tech, plan="editor", pace="max")
        assert tech.post(f"{API}/runs/{run_id}/launch").status_code == 202
        run = wait_end(tech, run_id)
    assert run["status"] == "completed", run
    assert run["plan_name"] == "editor" and run["settings"]["plan_version"] == 2
    assert run["plan"]["steps"][1]["pressure_mpa"] == 3.0 and len(run["results"]) == 1
