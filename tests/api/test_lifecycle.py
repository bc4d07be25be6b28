"""A run's life without races, bounded, with the bench's safety settings the bench's: through the
real server, its twin and the CAN stack. A launch racing a DELETE; an e-stop while another
client makes a heavy plan; a worker that hangs mid-brake; caps, ratings and ranges refused."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import httpx
import pytest

from tests.api.helpers import create, launch, wait_end, wait_until
from tests.api.test_estop import RESET, fault_estop, latch
from tests.server import descendants

pytestmark = pytest.mark.system

API = "/api/v1"
SHORT_SPIN = {
    "plan": {
        "name": "spin",
        "steps": [
            {"kind": "spin_up", "speed_rpm": 300, "settle_s": 0.1},
            {"kind": "brake", "pressure_mpa": 2.0},
        ],
    }
}


def test_a_plan_beyond_the_caps_is_a_422_naming_the_bound_and_nothing_is_stored(service):
    with service.client("tech") as tech:
        before = tech.get(f"{API}/runs").json()["total"]
        many = [{"kind": "spin_up"}, {"kind": "brake"}, {"kind": "wait"}] * 101
        long = [{"kind": "spin_up", "timeout_s": 3600}, {"kind": "brake", "timeout_s": 3600}] * 2
        for steps, words in ((many, "at most 300 steps"), (long, "cap on plan time is 7200 s")):
            r = tech.post(f"{API}/runs", json={"plan": {"name": "big", "steps": steps}})
            assert r.status_code == 422 and words in r.json()["message"], r.text
            assert r.json()["detail"][0]["loc"] == ["body", "plan", "steps"]
        assert tech.get(f"{API}/runs").json()["total"] == before


def test_safety_settings_are_the_benchs_within_its_ratings_and_an_admins(service):
    with service.client("admin") as admin, service.client("tech") as tech:
        bench = admin.get(f"{API}/benches/1").json()
        assert bench["link_timeout_s"] == 0.02
        ratings = {lim["name"]: lim["rating"] for lim in bench["limits"]}
        assert ratings["overspeed"] == pytest.approx(3000.0)
        for body, field in (
            ({"limits": {"overspeed": {"critical": 1e9}}}, "overspeed.critical"),
            ({"limits": {"overspeed": {"delay_s": 30}}}, "overspeed.delay_s"),
            ({"link_timeout_s": 1.0}, "link_timeout_s"),
        ):
            r = admin.put(f"{API}/benches/1/limits", json=body)
            assert r.status_code == 422 and field in r.text, r.text
        assert tech.put(f"{API}/benches/1/limits", json={"link_timeout_s": 0.05}).status_code == 403
        # a technician cannot set a run's link timeout either: it is no field of a run
        r = tech.post(f"{API}/runs", json={"plan": "paper", "stops": [1], "link_timeout_s": 1.0})
        assert r.status_code == 422
        done = admin.put(f"{API}/benches/1/limits", json={"link_timeout_s": 0.03})
        assert done.status_code == 200
        run_id = create(tech, plan="paper", stops=[1])
        assert tech.get(f"{API}/runs/{run_id}").json()["settings"]["link_timeout_s"] == 0.03
        assert (
            admin.put(f"{API}/benches/1/limits", json={"link_timeout_s": 0.02}).status_code == 200
        )
        assert tech.delete(f"{API}/runs/{run_id}").status_code == 204
        # the run keeps its plan's estimates from its creation
        run_id = create(tech, plan="paper", stops=[1])
        estimates = tech.get(f"{API}/runs/{run_id}").json()["settings"]["step_estimates_s"]
        assert len(estimates) == 3 and estimates[1] > 5.0  # the 1 MPa stop from 1500 rpm
        assert tech.delete(f"{API}/runs/{run_id}").status_code == 204


def _race(service, run_id: int) -> tuple[int, int]:
    """A launch and a DELETE of the same run at once: their status codes."""
    barrier = threading.Barrier(2)
    codes: dict[str, int] = {}
    token = service.login("tech")

    def call(name: str, method: str, path: str) -> None:
        with httpx.Client(base_url=service.url, timeout=30.0) as client:
            client.headers["Authorization"] = f"Bearer {token}"
            barrier.wait()
            codes[name] = client.request(method, path).status_code

    threads = [
        threading.Thread(target=call, args=("launch", "POST", f"{API}/runs/{run_id}/launch")),
        threading.Thread(target=call, args=("delete", "DELETE", f"{API}/runs/{run_id}")),
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return codes["launch"], codes["delete"]


def test_a_delete_racing_a_launch_50_times_leaves_one_consistent_outcome(service):
    """Either the launch won (202, the DELETE a 409) or the DELETE did (204, the launch a 404 or
    409); never a 500, never a bench left held."""
    outcomes = set()
    with service.client("tech") as tech:
        for _ in range(50):
            run_id = create(tech, **SHORT_SPIN)
            launched, deleted = _race(service, run_id)
            outcomes.add((launched, deleted))
            assert (launched, deleted) in {(202, 409), (404, 204), (409, 204)}, (launched, deleted)
            if launched == 202:
                tech.post(f"{API}/runs/{run_id}/abort")
                assert wait_end(tech, run_id)["status"] in ("aborted", "completed")
            else:
                assert tech.get(f"{API}/runs/{run_id}").status_code == 404
        assert tech.get(f"{API}/benches/1").json()["status"]["current_run_id"] is None
        done = wait_end(tech, launch(tech, **SHORT_SPIN))
        assert done["status"] == "completed", done
    assert len(outcomes) >= 1


@pytest.mark.realtime
def test_a_bench_estop_goes_out_while_other_clients_create_heavy_plans(service):
    """Four clients create 297-step plans of distinct stops (each simulated for its estimate:
    about 2 s of the service's CPU in all); the e-stop waits for none of it: it is answered,
    the bench already pressed, before they are."""
    steps = []
    for k in range(99):
        steps += [
            {"kind": "spin_up", "speed_rpm": 1500, "timeout_s": 20},
            {"kind": "brake", "pressure_mpa": 1.0 + k / 50, "timeout_s": 20},
            {"kind": "wait", "duration_s": 0.1, "timeout_s": 20},
        ]
    created: list[tuple[int, float]] = []
    token = service.login("tech")

    def heavy() -> None:
        with httpx.Client(base_url=service.url, timeout=120.0) as client:
            client.headers["Authorization"] = f"Bearer {token}"
            r = client.post(f"{API}/runs", json={"plan": {"name": "heavy", "steps": steps}})
            created.append((r.status_code, time.monotonic()))

    threads = [threading.Thread(target=heavy) for _ in range(4)]
    for thread in threads:
        thread.start()
    time.sleep(0.2)  # the heavy requests are under way
    with service.client("tech") as tech:
        assert tech.post(f"{API}/benches/1/estop").status_code == 200
        answered = time.monotonic()
        for thread in threads:
            thread.join()
        assert [code for code, _ in created] == [201] * 4
        assert answered < max(at for _, at in created)
        assert fault_estop(service) == 1
        assert tech.post(f"{API}/benches/1/estop/reset", json=RESET).status_code == 200


def _worker_pid(service, since: float) -> int:
    """The service's newest spawned process (the run's worker) started after `since` (UNIX s)."""
    ticks = os.sysconf("SC_CLK_TCK")
    boot = time.time() - float(Path("/proc/uptime").read_text().split()[0])
    found = []
    for pid in descendants(service.proc.pid):
        try:
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
            start = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19])
        except OSError:
            continue
        if b"multiprocessing.spawn" in cmdline and boot + start / ticks >= since - 1:
            found.append((start, pid))
    assert found, "no worker process"
    return max(found)[1]


@pytest.mark.realtime
def test_a_worker_stopped_mid_brake_has_the_bench_estopped_and_the_run_failed(service):
    with service.client("tech") as tech:
        since = time.time()
        run_id = launch(tech, plan="paper", stops=[1])
        wait_until(tech, run_id, lambda r: (r["progress"] or {}).get("step_kind") == "brake")
        pid = _worker_pid(service, since)
        os.kill(pid, signal.SIGSTOP)
        try:
            assert fault_estop(service) == 1  # the bench, while its worker is stopped
            run = wait_until(tech, run_id, lambda r: r["status"] != "running", timeout_s=60)
        finally:
            with pytest.raises(ProcessLookupError):  # killed after its chance to end safely
                os.kill(pid, signal.SIGCONT)
        assert run["status"] == "failed" and "hung" in run["outcome_detail"]
        events = tech.get(f"{API}/runs/{run_id}/events").json()
        assert [e["cause"] for e in events if e["kind"] == "service"] == ["worker_hung"]
        assert latch(tech)["latched"] and "worker_hung" in latch(tech)["by"]
        assert tech.post(f"{API}/benches/1/estop/reset", json=RESET).status_code == 200


def test_one_dry_run_per_user_at_a_time(service):
    with service.client("tech") as tech:
        # the paper's first stop: ≈ 1 s of a dry run, a launch or two in it
        first, second = (create(tech, plan="paper", stops=[1], dry_run=True) for _ in range(2))
        assert tech.post(f"{API}/runs/{first}/launch").status_code == 202
        busy = tech.post(f"{API}/runs/{second}/launch")
        assert busy.status_code == 409 and "has a dry run running already" in busy.text
        wait_end(tech, first, timeout_s=120)
        assert tech.post(f"{API}/runs/{second}/launch").status_code == 202
        wait_end(tech, second, timeout_s=120)
