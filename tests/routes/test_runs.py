"""POST /runs and the run's life in process: every refusal a 422 naming its field, the
object rules (whose run), and what a created run says about itself."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime

import pytest

from tests.routes.conftest import Api
from trackbench.service.monitor import BenchStatus, Latch

pytestmark = pytest.mark.api
FIRST_STOP = {"plan": "paper", "stops": [1]}


def field_of(answer) -> str:  # type: ignore[no-untyped-def]
    """The dotted field a 422 names (after body/query)."""
    assert answer.status_code == 422, answer.text
    return ".".join(str(part) for part in answer.json()["detail"][0]["loc"][1:])


def test_a_created_run_carries_its_plan_clock_seed_and_estimates(api: Api):
    r = api.post("tech", "/runs", json={**FIRST_STOP, "seed": 7})
    assert r.status_code == 201, r.text
    run = r.json()
    assert run["status"] == "created" and run["operator"] == "tech:test" and run["kind"] == "bench"
    assert run["plan_name"] == "paper (stops 1)" and run["roads"] == ["horizontal"]
    assert run["settings"]["clock"] == "lockstep" and run["settings"]["seed"] == 7
    estimates = run["settings"]["step_estimates_s"]
    assert len(estimates) == len(run["plan"]["steps"]) and all(e > 0 for e in estimates)
    listed = api.get("boss", "/runs").json()
    assert listed["total"] == 1 and listed["items"][0]["id"] == run["id"]


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"plan": "no such plan"}, "plan"),
        ({"plan": "paper", "stops": [99]}, "stops"),
        ({**FIRST_STOP, "bench_id": 99}, "bench_id"),
        ({**FIRST_STOP, "vehicle_id": 99}, "vehicle_id"),
        ({**FIRST_STOP, "twin_set": {"no_such_field": 1.0}}, "twin_set.no_such_field"),
        ({**FIRST_STOP, "seed": 1, "twin_set": {"seed": 2}}, "twin_set.seed"),
        ({**FIRST_STOP, "blending": {"retarder_full_rpm": -5.0}}, "blending.retarder_full_rpm"),
        ({**FIRST_STOP, "variant": "z"}, "variant"),
        ({"plan": {"name": "x", "steps": [{"kind": "fly"}]}}, "plan.steps[0].kind"),
    ],
)
def test_each_refusal_names_its_field_and_stores_nothing(api: Api, body, field):
    assert field_of(api.post("tech", "/runs", json=body)).startswith(field.split("[")[0])
    assert api.get("tech", "/runs").json()["total"] == 0


def test_a_hardware_bench_keeps_its_clock_and_its_truth(hardware: Api):
    assert field_of(hardware.post("tech", "/runs", json={**FIRST_STOP, "clock": "lockstep"})) == (
        "clock"
    )
    twin_set = {**FIRST_STOP, "twin_set": {"brake_mu_scale": 1.1}}
    assert field_of(hardware.post("tech", "/runs", json=twin_set)) == "twin_set"
    made = hardware.post("tech", "/runs", json=FIRST_STOP).json()
    assert made["settings"]["clock"] == "realtime" and made["settings"]["twin"] is None


def test_only_the_operator_or_an_admin_deletes_a_run_and_a_manager_creates_none(api: Api):
    run_id = api.post("tech", "/runs", json=FIRST_STOP).json()["id"]
    assert api.post("boss", "/runs", json=FIRST_STOP).status_code == 403
    assert api.delete("tech2", f"/runs/{run_id}").status_code == 403
    assert api.delete("tech", f"/runs/{run_id}").status_code == 204
    assert api.get("tech", f"/runs/{run_id}").status_code == 404


def test_without_a_token_nothing_but_a_401(api: Api):
    r = api.client.get("/api/v1/runs")
    assert r.status_code == 401 and r.headers["WWW-Authenticate"] == "Bearer"
    r = api.client.get("/api/v1/runs", headers={"Authorization": "Bearer wrong"})
    assert r.status_code == 401


@pytest.mark.parametrize("path", ["/runs", "/alarms"])
def test_a_time_whose_utc_leaves_the_calendar_is_a_422_naming_it(api: Api, path: str):
    """Found by the fuzz test: 0001-01-01T00:00+01:00 is year 0 in UTC, which overflowed at the
    driver (a 500); the boundary names the field instead."""
    for name, value in (
        ("since", "0001-01-01T00:00:00+01:00"),
        ("until", "9999-12-31T23:59-01:00"),
    ):
        r = api.get("boss", path, params={name: value})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", name], r.text
    assert api.get("boss", path, params={"since": "2026-01-01T00:00:00"}).status_code == 200


@dataclass
class Monitor:
    """A bench handle as a launch reads it (service/monitor.py BenchMonitor)."""

    status: BenchStatus
    latch: Latch | None = None


@pytest.mark.parametrize(
    ("monitor", "code", "sentence"),
    [
        (Monitor(BenchStatus(connected=False, detail="no frame")), "busy", "no link to bench-1"),
        (
            Monitor(BenchStatus(connected=True), Latch(datetime.now(UTC), "tech: bench e-stop")),
            "latched",
            "its e-stop is latched (tech: bench e-stop",
        ),
    ],
)
def test_a_launch_on_an_unlinked_or_latched_bench_is_a_409_with_its_code(
    api: Api, monitor: Monitor, code: str, sentence: str
):
    """The launch's bench check is the queue's (admission.py bench_refusal): nothing starts."""
    api.client.app.state.manager.monitors[api.bench_id] = monitor  # type: ignore[attr-defined]
    run_id = api.post("tech", "/runs", json=FIRST_STOP).json()["id"]
    refused = api.post("tech", f"/runs/{run_id}/launch")
    assert refused.status_code == 409 and refused.json()["code"] == code, refused.text
    assert sentence in refused.json()["detail"]
    assert api.get("tech", f"/runs/{run_id}").json()["status"] == "created"
