"""Calibration over HTTP (issue 18): each sensor's records and state, flagged "calibrate soon"
at 90 % of its interval and "overdue" after; an overdue sensor refuses a launch naming it,
unless an admin overrides it with a reason (audited); the run keeps the state it ran with."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest

from tests.api.helpers import create, launch, wait_end
from tests.plans import short_body

pytestmark = pytest.mark.system

API = "/api/v1"
SHORT = {"plan": short_body(), "pace": "max"}


def record_body(sensor: str, done_days_ago: float, due_in_days: float, **extra: object) -> dict:
    now = datetime.now(UTC)
    return {
        "sensor": sensor,
        "calibrated_at": (now - timedelta(days=done_days_ago)).isoformat(),
        "due_at": (now + timedelta(days=due_in_days)).isoformat(),
        "certificate": f"CAL-{sensor}",
        **extra,
    }


def test_sensor_states_an_overdue_refusal_and_the_admins_override(service):
    with service.client("tech") as tech, service.client("admin") as admin:
        url = f"{API}/benches/1/calibration"
        states = tech.get(url).json()["sensors"]
        assert len(states) == 9 and {s["state"] for s in states.values()} == {"not calibrated"}

        assert tech.post(url, json=record_body("pressure_left", 95, 5)).status_code == 201
        made = tech.post(url, json=record_body("temperature_left", 1, 364, offset=5.0))
        assert made.status_code == 201 and made.json()["by"] == "tech"
        bad = tech.post(url, json=record_body("speed_left", 1, -2))
        assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["body", "due_at"]
        nope = tech.post(url, json=record_body("speedo", 1, 2))
        assert nope.status_code == 422 and nope.json()["detail"][0]["loc"] == ["body", "sensor"]
        card = tech.get(f"{API}/benches/1").json()["calibration"]
        assert card["pressure_left"]["state"] == "calibrate soon"
        assert card["temperature_left"]["state"] == "ok"

        ran = wait_end(tech, launch(tech, **SHORT))
        assert ran["status"] == "completed"
        kept = ran["settings"]["calibration"]
        assert kept["temperature_left"]["offset"] == 5.0 and kept["speed_left"]["state"] == (
            "not calibrated"
        )

        assert tech.post(url, json=record_body("speed_right", 400, -1)).status_code == 201
        run_id = create(tech, **SHORT)
        refused = tech.post(f"{API}/runs/{run_id}/launch")
        assert refused.status_code == 409 and "speed_right" in refused.json()["detail"]
        assert refused.json()["code"] == "calibration_overdue"
        assert "CAL-speed_right" in refused.json()["detail"]
        reason = {"calibration_override": "checked against the reference tachometer today"}
        assert tech.post(f"{API}/runs/{run_id}/launch", json=reason).status_code == 403
        assert admin.post(f"{API}/runs/{run_id}/launch", json=reason).status_code == 202
        overridden = wait_end(tech, run_id)
        assert overridden["settings"]["calibration_override"] == reason["calibration_override"]
        assert overridden["settings"]["calibration"]["speed_right"]["state"] == "overdue"
        audit = admin.get(f"{API}/audit").json()
        assert any(
            e["action"] == "launch"
            and e["detail"].get("calibration_override") == reason["calibration_override"]
            for e in audit
        )
