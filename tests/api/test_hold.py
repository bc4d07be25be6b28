"""Hold and resume over HTTP (issue 18): a hold during a brake brings the bench to rest with the
test time standing; resume repeats the stop from its spin-up, and the run completes with the
repeat as its one scored stop; the hold is in the events, the report and the audit; what cannot
be held or resumed is a 409 with the reason, and a reader may do neither."""

from __future__ import annotations

import pytest

from tests.api.helpers import create, launch, wait_end, wait_until
from tests.plans import short_body, slow_stop_body

pytestmark = pytest.mark.system

API = "/api/v1"


def held(run: dict) -> str | None:
    return (run.get("progress") or {}).get("held")


def test_a_hold_during_a_brake_then_resume_completes_the_run_with_the_repeat_scored(service):
    with service.client("tech") as tech, service.client("boss") as boss:
        run_id = launch(tech, plan=slow_stop_body())
        wait_until(tech, run_id, lambda r: (r.get("progress") or {}).get("step_kind") == "brake")
        assert boss.post(f"{API}/runs/{run_id}/hold").status_code == 403  # a reader
        order = tech.post(f"{API}/runs/{run_id}/hold")
        assert order.status_code == 200, order.text
        assert order.json()["status"] == "holding"
        again = tech.post(f"{API}/runs/{run_id}/hold")
        assert again.status_code == 409 and "held already" in again.json()["detail"]
        assert again.json()["code"] == "hold"
        at_rest = wait_until(tech, run_id, lambda r: held(r) == "held", timeout_s=30)
        assert at_rest["status"] == "running"
        # the test time stands while held
        later = wait_until(tech, run_id, lambda r: r["samples"] > at_rest["samples"] + 500)
        assert later["progress"]["elapsed_s"] == pytest.approx(
            at_rest["progress"]["elapsed_s"], abs=0.05
        )
        assert tech.post(f"{API}/runs/{run_id}/resume").json()["status"] == "resuming"
        run = wait_end(tech, run_id)
        assert run["status"] == "completed", run

        events = tech.get(f"{API}/runs/{run_id}/events").json()
        hold = [(e["cause"], e["detail"]) for e in events if e["kind"] == "hold"]
        assert [cause for cause, _ in hold] == ["hold", "held", "resume"]
        assert "stop 1 unscored (samples " in hold[0][1]
        steps = [e["cause"] for e in events if e["kind"] == "step"]
        assert steps == ["spin_up", "brake", "spin_up", "brake", "wait"]
        (row,) = run["results"]  # one stop scored: the repeat
        assert row["pressure_mpa"] == 1.0
        report = tech.get(f"{API}/runs/{run_id}/report.html")
        assert "held by the operator" in report.text
    with service.client("admin") as admin:
        audit = admin.get(f"{API}/audit").json()
    actions = [a["action"] for a in audit if a["target"] == f"run {run_id}"]
    assert actions.count("hold") == 1 and actions.count("resume") == 1


def test_what_cannot_be_held_or_resumed_is_a_409_with_the_reason(service):
    with service.client("tech") as tech:
        created = create(tech, plan=short_body())
        refused = tech.post(f"{API}/runs/{created}/hold")
        assert refused.status_code == 409 and "not running" in refused.json()["detail"]
        assert tech.post(f"{API}/runs/999999/hold").status_code == 404
        paper = create(tech, plan="paper")  # its dry run takes seconds: it is running
        dry = tech.post(f"{API}/runs/{paper}/dry-run").json()["id"]
        wait_until(tech, dry, lambda r: r["status"] == "running")
        answer = tech.post(f"{API}/runs/{dry}/hold")
        assert answer.status_code == 409 and "dry run" in answer.json()["detail"]
        tech.post(f"{API}/runs/{dry}/abort")
        run_id = launch(tech, plan=slow_stop_body())
        wait_until(tech, run_id, lambda r: r["status"] == "running")
        unheld = tech.post(f"{API}/runs/{run_id}/resume")
        assert unheld.status_code == 409 and "not held" in unheld.json()["detail"]
        assert tech.post(f"{API}/runs/{run_id}/abort").status_code == 200
        assert wait_end(tech, run_id)["status"] == "aborted"
        wait_end(tech, dry)
