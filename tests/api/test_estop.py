"""The e-stop as a bench's safety chain has it, through the real server, twin and CAN stack: it
overrides an abort, latches on the bench (FaultEStop on the bus), blocks launches, and only an
audited reset with a reason clears it."""

from __future__ import annotations

import time

import pytest

from tests.api.helpers import create, launch, wait_end, wait_until
from tests.server import open_service_bus
from trackbench.bench.bus import BusConfig
from trackbench.bench.protocol import Protocol

pytestmark = pytest.mark.system

P = Protocol()
RESET = {"reason": "checked the bench after the test's e-stop"}


def fault_estop(service) -> int:
    """BENCH_STATUS.FaultEStop as the bench sends it now (a client of its bus)."""
    with service.client("tech") as tech:
        config = BusConfig.parse(tech.get("/api/v1/benches/1").json()["bus"])
    bus = open_service_bus(config)
    try:
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            msg = bus.recv(0.1)
            if msg is not None and (frame := P.decode(msg)).name == "BENCH_STATUS":
                return int(frame.signals["FaultEStop"])
    finally:
        bus.shutdown()
    raise AssertionError("no BENCH_STATUS on the bus")


def latch(client) -> dict:
    return client.get("/api/v1/benches/1").json()["status"]["estop"]


def test_a_bench_estop_latches_blocks_launches_and_only_an_audited_reset_clears_it(service):
    with service.client("tech") as tech, service.client("boss") as boss:
        order = tech.post("/api/v1/benches/1/estop")
        assert order.status_code == 200 and order.json()["status"] == "estop"
        assert latch(tech)["latched"] and "tech: bench e-stop" in latch(tech)["by"]
        assert fault_estop(service) == 1
        run_id = create(tech, plan="paper", stops=[1])
        refused = tech.post(f"/api/v1/runs/{run_id}/launch")
        assert refused.status_code == 409 and refused.json()["code"] == "latched"
        assert "e-stop is latched" in refused.json()["detail"]
        assert "/benches/1/estop/reset" in refused.json()["detail"]
        assert tech.get(f"/api/v1/runs/{run_id}").json()["status"] == "created"
        # no reason, a manager: refused, nothing changed
        for client, body, status in (
            (tech, {}, 422),
            (tech, {"reason": ""}, 422),
            (boss, RESET, 403),
        ):
            assert client.post("/api/v1/benches/1/estop/reset", json=body).status_code == status
        assert latch(tech)["latched"] and fault_estop(service) == 1
        done = tech.post("/api/v1/benches/1/estop/reset", json=RESET)
        assert done.status_code == 200, done.text
        assert done.json()["status"]["estop"] == {"latched": False}
        assert fault_estop(service) == 0
        assert tech.post(f"/api/v1/runs/{run_id}/launch").status_code == 202
        wait_end(tech, run_id)
    with service.client("admin") as admin:
        audit = admin.get("/api/v1/audit").json()
        reset = next(
            a for a in audit if a["action"] == "estop_reset" and not a["detail"].get("refused")
        )
        assert reset["actor"] == "tech" and reset["detail"]["reason"] == RESET["reason"]
        assert "bench e-stop" in reset["detail"]["latched_by"]


@pytest.mark.realtime
def test_an_estop_10_ms_after_an_abort_overrides_it_and_latches(service):
    with service.client("tech") as tech:
        run_id = launch(tech, plan="paper", stops=[1])
        wait_until(tech, run_id, lambda r: (r["progress"] or {}).get("step_kind") == "brake")
        assert tech.post(f"/api/v1/runs/{run_id}/abort").status_code == 200
        time.sleep(0.01)
        assert tech.post(f"/api/v1/runs/{run_id}/estop").json()["status"] == "stopping"
        refused = tech.post("/api/v1/benches/1/estop/reset", json=RESET)
        if tech.get(f"/api/v1/runs/{run_id}").json()["status"] == "running":
            assert refused.status_code == 409 and "still on the bench" in refused.text
        run = wait_end(tech, run_id)
        assert run["status"] == "aborted"
        events = tech.get(f"/api/v1/runs/{run_id}/events").json()
        assert [e["cause"] for e in events if e["kind"] == "safe_state"] == ["abort", "operator"]
        assert next(e for e in events if e["kind"] == "end")["cause"] == "operator"
        assert latch(tech)["latched"] and fault_estop(service) == 1
        again = tech.post(f"/api/v1/runs/{run_id}/estop")  # never refused, even when over
        assert again.status_code == 200 and again.json()["status"] == "aborted"
        assert tech.post("/api/v1/benches/1/estop/reset", json=RESET).status_code == 200


@pytest.mark.parametrize(
    "body", [{"reason": "x" * 501}, {"reason": "ok", "extra": 1}, {"why": "no"}]
)
def test_a_reset_body_is_checked(service, body):
    with service.client("tech") as tech:
        r = tech.post("/api/v1/benches/1/estop/reset", json=body)
        assert r.status_code == 422 and r.json()["detail"][0]["loc"][0] == "body"
