"""A bench on its own PC (issue 17): `trackbench agent` beside its twin serves the bench to a real
service over its link. A run on it completes as on the service's own bench; a cut link stops the
bench by itself and the run arrives whole once the link is back, the outage recorded; the bench's
e-stop and its audited reset go through the agent; only a bench token opens the link."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect

from tests.agents import AgentProcess, bench_token, wait_bench
from tests.api.helpers import create, launch, wait_end, wait_until
from tests.api.test_estop import RESET
from tests.plans import short_body
from tests.proxy import Proxy
from tests.server import Service, running_service

pytestmark = pytest.mark.system

API = "/api/v1"


def _plan(wait_s: float) -> dict:
    return {"plan": short_body(wait_s), "seed": 5}


@pytest.fixture(scope="module")
def lab(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    with running_service(tmp_path_factory.mktemp("lab")) as running:
        yield running


@pytest.fixture
def agent(lab: Service, tmp_path: Path) -> Iterator[tuple[AgentProcess, Proxy, int]]:
    """An agent reaching the service through a proxy that can be cut; its bench's id."""
    name = f"lab-{tmp_path.name[-12:].replace('_', '-')}"
    token = bench_token(lab, name)
    proxy = Proxy(lab.port)
    process = AgentProcess(f"http://127.0.0.1:{proxy.port}", token, tmp_path)
    try:
        with lab.client("tech") as tech:
            bench = wait_bench(tech, name)
        yield process, proxy, bench["id"]
    finally:
        process.stop()
        proxy.close()


def test_a_run_on_an_agents_bench_completes_as_on_the_services_own(lab, agent):
    _, _, bench_id = agent
    with lab.client("tech") as tech:
        bench = tech.get(f"{API}/benches/{bench_id}").json()
        assert bench["twin"] and bench["clocks"] == ["lockstep", "realtime"]
        run_id = launch(tech, bench_id=bench_id, **_plan(0.5))
        run = wait_end(tech, run_id)
        assert run["status"] == "completed" and run["verdict"] in ("pass", "fail"), run
        assert run["samples"] == run["summary"]["loop"]["periods"] > 2000
        listed = tech.get(f"{API}/runs", params={"bench_id": bench_id}).json()["items"]
        assert [r["id"] for r in listed] == [run_id]
        report = tech.get(f"{API}/runs/{run_id}/report")
        assert report.status_code == 200 and report.json()["results"]


def test_a_cut_link_stops_the_bench_by_itself_and_the_run_arrives_whole(lab, agent):
    process, proxy, bench_id = agent
    with lab.client("tech") as tech:
        run_id = launch(tech, bench_id=bench_id, **_plan(30.0))
        wait_until(tech, run_id, lambda r: (r["progress"] or {}).get("step_kind") == "wait")
        proxy.cut()
        time.sleep(4.0)  # the agent's service timeout is 1 s: the bench stops meanwhile
        assert tech.get(f"{API}/runs/{run_id}").json()["status"] == "running"  # no word yet
        proxy.mend()
        run = wait_end(tech, run_id)
        events = tech.get(f"{API}/runs/{run_id}/events").json()
    assert run["status"] == "aborted", run
    causes = [(e["kind"], e["cause"]) for e in events]
    assert ("safe_state", "service_lost") in causes
    lost, restored = (
        causes.index(("service", "agent_link_lost")),
        causes.index(("service", "agent_link_restored")),
    )
    assert lost < restored
    assert events[restored]["value"] >= 3.0  # the outage's length, s
    assert run["samples"] == run["summary"]["loop"]["periods"]  # every period the bench ran, stored
    deadline = time.monotonic() + 10  # the run's spool goes once its end is acknowledged
    while list(process.spool.glob("*.jsonl")):
        assert time.monotonic() < deadline, "the agent kept a delivered run's spool"
        time.sleep(0.1)


def test_the_benchs_estop_and_its_reset_go_through_its_agent(lab, agent):
    _, _, bench_id = agent
    with lab.client("tech") as tech:
        assert tech.post(f"{API}/benches/{bench_id}/estop").json()["status"] == "estop"
        assert tech.get(f"{API}/benches/{bench_id}").json()["status"]["estop"]["latched"]
        deadline = time.monotonic() + 15
        while "FaultEStop" not in tech.get(f"{API}/benches/{bench_id}").json()["status"]["faults"]:
            assert time.monotonic() < deadline, "the bench never reported its e-stop latched"
            time.sleep(0.25)
        refused = tech.post(f"{API}/runs/{create(tech, bench_id=bench_id, **_plan(0.1))}/launch")
        assert refused.status_code == 409
        reset = tech.post(f"{API}/benches/{bench_id}/estop/reset", json=RESET)
        assert reset.status_code == 200, reset.text
        assert reset.json()["status"]["estop"] == {"latched": False}


def test_only_a_bench_token_opens_the_link_and_only_for_a_bench_of_its_own(lab):
    url = f"ws://127.0.0.1:{lab.port}{API}/agents/link"
    hello = {"type": "hello", "axle": "rigid", "bus": "interface=virtual", "twin": True}

    def opened(token: str):  # type: ignore[no-untyped-def]
        return connect(url, additional_headers={"Authorization": f"Bearer {token}"}, proxy=None)

    with lab.client("admin") as admin:
        r = admin.post(f"{API}/tokens", json={"name": "automation", "role": "technician"})
    for token in ("not-a-token", r.json()["token"]):  # no token; a token, but not a bench's
        with pytest.raises(InvalidStatus) as refused:
            opened(token).close()
        assert refused.value.response.status_code == 403  # closed before the handshake's end
    with opened(bench_token(lab, "bench-1")) as ws:  # the service's own bench's name
        ws.send(json.dumps(hello))
        with pytest.raises(ConnectionClosed) as closed:
            ws.recv(10)
        assert closed.value.rcvd is not None and closed.value.rcvd.code == 4409


def test_a_service_without_benches_of_its_own_serves_its_agents(tmp_path):
    """docker-compose.yml's layout: `serve --benches 0`, every bench an agent's."""
    service = Service(tmp_path / "service", env={"TRACKBENCH_BENCHES": "0"}).start()
    try:
        service.add_users()
        with service.client("tech") as tech:
            assert tech.get(f"{API}/benches").json() == []
            r = tech.post(f"{API}/runs", json=_plan(0.1))
            assert r.status_code == 422 and "no bench is registered yet" in r.text
            assert r.json()["detail"][0]["loc"] == ["body", "bench_id"]
            process = AgentProcess(service.url, bench_token(service, "lab-1"), tmp_path)
            try:
                bench = wait_bench(tech, "lab-1")
                run = wait_end(tech, launch(tech, **_plan(0.1)))  # the one bench: the default
                assert run["status"] == "completed" and run["bench_id"] == bench["id"]
            finally:
                process.stop()
    finally:
        service.close()
