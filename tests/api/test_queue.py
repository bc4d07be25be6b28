"""The run queue over HTTP (issue 17), on a service with two embedded twins: queued runs start in
turn when their bench is free, on any bench of their kind if asked, never on a latched bench;
a technician reorders and removes only their own entries; every transition is an event."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import httpx
import pytest

from tests.api.helpers import create, launch, wait_end, wait_until
from tests.api.test_estop import RESET
from tests.plans import short_body
from tests.server import PASSWORDS, Service, running_service

pytestmark = pytest.mark.system

API = "/api/v1"
SHORT = {"plan": short_body(), "pace": "max"}  # lockstep as fast as it goes: the order counts


@pytest.fixture(scope="module")
def lab(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    with running_service(tmp_path_factory.mktemp("queue"), env={"TRACKBENCH_BENCHES": "2"}) as lab:
        with lab.client("admin") as admin:
            tina = {"username": "tina", "password": PASSWORDS["tina"], "role": "technician"}
            assert admin.post(f"{API}/users", json=tina).status_code == 201
        yield lab


def _queue(client: httpx.Client, run_id: int, any_bench: bool = False) -> dict[str, Any]:
    r = client.post(f"{API}/queue", json={"run_id": run_id, "any_bench": any_bench})
    assert r.status_code == 201, r.text
    return dict(r.json())


def _queued(client: httpx.Client, bench_id: int | None = None) -> list[dict[str, Any]]:
    params = {"bench_id": bench_id} if bench_id else {}
    return list(client.get(f"{API}/queue", params=params).json()["items"])


def _queue_events(client: httpx.Client, run_id: int) -> list[str]:
    events = client.get(f"{API}/runs/{run_id}/events").json()
    return [e["cause"] for e in events if e["kind"] == "queue"]


def _wait_empty(client: httpx.Client, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    while _queued(client) and time.monotonic() < deadline:
        time.sleep(0.25)
    assert _queued(client) == []


def test_queued_runs_start_in_turn_when_their_bench_is_free(lab):
    with lab.client("tech") as tech:
        one, _ = (b["id"] for b in tech.get(f"{API}/benches").json())
        first, second = create(tech, bench_id=one, **SHORT), create(tech, bench_id=one, **SHORT)
        _queue(tech, first)
        entry = _queue(tech, second)
        assert entry["owner"] == "tech" and entry["bench_id"] == one
        wait_until(tech, first, lambda r: r["status"] != "created", timeout_s=30)
        (waiting,) = _queued(tech, one)
        assert waiting["run_id"] == second and waiting["estimated_bench_id"] == one
        assert waiting["estimated_start_s"] is not None and waiting["estimated_start_s"] >= 0
        assert waiting["duration_s"] > 1.0  # the short plan's step estimates
        ended = [wait_end(tech, run_id) for run_id in (first, second)]
        assert [r["status"] for r in ended] == ["completed", "completed"], ended
        assert ended[1]["started_at"] >= ended[0]["ended_at"]
        assert _queue_events(tech, second)[:2] == ["queued", "waiting"]
        assert _queue_events(tech, second)[-1] == "starting"


def test_an_entry_for_any_bench_of_its_kind_starts_on_the_free_one(lab):
    with lab.client("tech") as tech:
        one, two = (b["id"] for b in tech.get(f"{API}/benches").json())
        holder = launch(tech, bench_id=one, plan=short_body(3.0))
        run_id = create(tech, bench_id=one, **SHORT)
        assert _queue(tech, run_id, any_bench=True)["kind"] == "rigid/twin"
        ended = wait_end(tech, run_id)
        assert ended["status"] == "completed" and ended["bench_id"] == two
        assert wait_end(tech, holder)["status"] == "completed"


def test_only_ones_own_entries_move_and_go_and_a_latched_bench_starts_none(lab):
    with lab.client("tech") as tech, lab.client("tina") as tina, lab.client("admin") as admin:
        _, two = (b["id"] for b in tech.get(f"{API}/benches").json())
        assert tech.post(f"{API}/benches/{two}/estop").status_code == 200
        a, b = (create(tech, bench_id=two, **SHORT) for _ in range(2))
        c = create(tina, bench_id=two, **SHORT)
        entries = [_queue(tech, a)["id"], _queue(tech, b)["id"], _queue(tina, c)["id"]]
        again = tech.post(f"{API}/queue", json={"run_id": a})
        assert again.status_code == 409 and "queued already" in again.text
        time.sleep(1.0)  # two passes of the scheduler
        listed = _queued(tech, two)
        assert [e["run_id"] for e in listed] == [a, b, c]
        assert all("bench-2: its e-stop is latched" in e["waiting"] for e in listed), listed
        assert all(e["estimated_start_s"] is None for e in listed)

        moved = tech.patch(f"{API}/queue/{entries[1]}", json={"position": 1})
        assert moved.status_code == 200, moved.text
        assert [e["run_id"] for e in moved.json()["items"]] == [b, a, c]
        refused = tech.patch(f"{API}/queue/{entries[1]}", json={"position": 3})
        assert refused.status_code == 403 and "tina's" in refused.json()["detail"]
        assert tech.delete(f"{API}/queue/{entries[2]}").status_code == 403
        bad = tech.patch(f"{API}/queue/{entries[1]}", json={"position": 0})
        assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["body", "position"]
        assert admin.patch(f"{API}/queue/{entries[2]}", json={"position": 1}).status_code == 200
        assert tech.delete(f"{API}/queue/{entries[0]}").status_code == 204
        assert tech.get(f"{API}/runs/{a}").json()["status"] == "created"  # the run stays

        assert tech.post(f"{API}/benches/{two}/estop/reset", json=RESET).status_code == 200
        _wait_empty(tech)
        ended = [wait_end(tech, run_id) for run_id in (c, b)]
        assert [r["status"] for r in ended] == ["completed", "completed"], ended
        assert ended[1]["started_at"] >= ended[0]["ended_at"]  # tina's first: the admin's order
        assert _queue_events(tech, c) == ["queued", "waiting", "moved", "starting"]
        assert _queue_events(tech, a) == ["queued", "waiting", "removed"]


def test_what_cannot_wait_is_refused_with_its_reason(lab):
    with lab.client("tech") as tech, lab.client("boss") as boss:
        dry = create(tech, dry_run=True, **SHORT)
        r = tech.post(f"{API}/queue", json={"run_id": dry})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "run_id"]
        assert tech.post(f"{API}/queue", json={"run_id": 10**9}).status_code == 404
        mine = create(tech, **SHORT)
        assert boss.post(f"{API}/queue", json={"run_id": mine}).status_code == 403  # a reader
        assert boss.get(f"{API}/queue").status_code == 200
        _queue(tech, mine)
        _wait_empty(tech)
        assert wait_end(tech, mine)["status"] == "completed"
        ran = tech.post(f"{API}/queue", json={"run_id": mine})
        assert ran.status_code == 409 and "is completed" in ran.text
