"""A calibration's times at the boundary: found by the fuzz test, a naive and an aware time (or
one whose UTC leaves the calendar) reached the route and answered a 500."""

from __future__ import annotations

import pytest

from tests.routes.conftest import Api

pytestmark = pytest.mark.api


def _record(calibrated_at: str, due_at: str) -> dict[str, object]:
    return {
        "sensor": "speed_left",
        "calibrated_at": calibrated_at,
        "due_at": due_at,
        "certificate": "DKD-K-12345 2026-0042",
    }


def test_a_naive_time_is_taken_as_utc_beside_an_aware_one(api: Api):
    path = f"/benches/{api.bench_id}/calibration"
    r = api.post("tech", path, json=_record("2026-01-01T00:00:00", "2027-01-01T00:00:00+01:00"))
    assert r.status_code == 201, r.text
    assert r.json()["calibrated_at"].startswith("2026-01-01T00:00:00")
    r = api.post("tech", path, json=_record("2026-01-01T00:00:00Z", "2026-01-01T00:00:00"))
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == "due_at", r.text


@pytest.mark.parametrize(
    ("field", "value"),
    [("calibrated_at", "0001-01-01T00:00:00+01:00"), ("due_at", "9999-12-31T23:59:00-01:00")],
)
def test_a_time_whose_utc_leaves_the_calendar_is_a_422_naming_it(api: Api, field, value):
    times = {"calibrated_at": "2026-01-01T00:00:00Z", "due_at": "2027-01-01T00:00:00Z"}
    times[field] = value
    path = f"/benches/{api.bench_id}/calibration"
    r = api.post("tech", path, json=_record(**times))
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", field], r.text
    assert api.get("tech", path).json()["records"] == []
