"""Alarms over HTTP (issue 18): a run whose spindle goes beyond the overspeed limit (lowered by an
admin for the test) raises a warning and then a critical alarm; each is a record with its
channel, value, limit, start and end; the critical one refuses the bench's next launch until
someone acknowledges it, with a comment, once; the report carries the records."""

from __future__ import annotations

import pytest

from tests.api.helpers import create, launch, wait_end
from tests.api.test_estop import RESET
from tests.plans import short_body

pytestmark = pytest.mark.system

API = "/api/v1"
SHORT = {"plan": short_body(), "pace": "max"}
LOWERED = {"limits": {"overspeed": {"warning": 400.0, "critical": 500.0}}}  # the plan: 600 rpm
RESTORED = {"limits": {"overspeed": {"warning": 1700.0, "critical": 1900.0}}}


def test_a_critical_alarm_is_recorded_and_holds_the_bench_until_acknowledged(service):
    with service.client("admin") as admin, service.client("tech") as tech:
        with service.client("boss") as boss:
            assert admin.put(f"{API}/benches/1/limits", json=LOWERED).status_code == 200
            over = wait_end(tech, launch(tech, **SHORT))
            assert over["status"] == "aborted", over
            assert admin.put(f"{API}/benches/1/limits", json=RESTORED).status_code == 200

            page = tech.get(f"{API}/alarms", params={"run_id": over["id"]}).json()
            levels = {(a["level"], a["channel"][:9]) for a in page["items"]}
            assert ("critical", "speed_rpm") in levels and ("warning", "speed_rpm") in levels
            criticals = [a for a in page["items"] if a["level"] == "critical"]  # a side each
            for critical in criticals:
                assert critical["name"] == "overspeed" and critical["bound"] == 500.0
                assert critical["value"] > 500.0 and critical["unit"] == "rpm"
                assert critical["end_t_s"] is not None
                assert critical["end_t_s"] >= critical["start_t_s"]
                assert critical["acked_at"] is None

            for critical in sorted(criticals, key=lambda a: (a["started_at"], a["id"])):
                refused = tech.post(f"{API}/runs/{create(tech, **SHORT)}/launch")
                assert refused.status_code == 409, refused.text
                assert "critical alarm nobody has acknowledged" in refused.json()["detail"]
                assert refused.json()["code"] == "alarm"
                assert f"/alarms/{critical['id']}/ack" in refused.json()["detail"]
                url = f"{API}/alarms/{critical['id']}/ack"
                assert boss.post(url, json={"comment": "seen it"}).status_code == 403  # a reader
                short = tech.post(url, json={"comment": "ok"})
                assert short.status_code == 422
                assert short.json()["detail"][0]["loc"] == ["body", "comment"]
                acked = tech.post(url, json={"comment": "limit lowered for the test; bench fine"})
                assert acked.status_code == 200 and acked.json()["acked_by"] == "tech"
                again = tech.post(url, json={"comment": "once more"})
                assert again.status_code == 409 and "acknowledged by tech" in again.text

        filtered = tech.get(f"{API}/alarms", params={"ack": "unacknowledged", "level": "critical"})
        assert filtered.json()["items"] == []
        ended = tech.get(f"{API}/alarms", params={"bench_id": 1, "state": "ended"}).json()
        assert ended["total"] >= 2
        assert tech.get(f"{API}/alarms", params={"state": "now"}).status_code == 422
        old = tech.get(f"{API}/alarms", params={"since": "2000-01-01", "until": "2000-01-02"})
        assert old.json()["total"] == 0

        report = tech.get(f"{API}/runs/{over['id']}/report").json()
        assert any(a["acked_by"] == "tech" for a in report["alarms"])
        # a critical limit e-stops the bench, which latches: its reset is the other half
        assert tech.post(f"{API}/benches/1/estop/reset", json=RESET).status_code == 200
        after = wait_end(tech, launch(tech, **SHORT))
        assert after["status"] == "completed", after["outcome_detail"]
