"""A lab of benches (issue 17): four embedded benches running a paper stop at once on this 2-core
machine, in lockstep, one live client each; and a bench agent whose link to the service is cut
for 30 s mid-run."""

from __future__ import annotations

import asyncio
import json
import re
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from tests.agents import AgentProcess, bench_token, wait_bench
from tests.proxy import Proxy
from tests.server import Service
from websockets.asyncio.client import connect

from benchmarks.report import Figure

BENCHES = 4
PAPER_STOP = {"plan": "paper", "stops": [1]}  # 1500 rpm → 0 at 1 MPa, ≈ 14 s of bench time
CUT_S = 30.0  # issue 17: "agent link cut for 30 s mid-run"
TURNING = {
    "plan": {
        "name": "turning",
        "steps": [
            # held at 600 rpm for a minute: the link is cut while the bench turns
            {"kind": "spin_up", "speed_rpm": 600, "settle_s": 60.0},
            {"kind": "brake", "pressure_mpa": 2.0},
        ],
    }
}
CUT_AFTER_S = 5.0  # into the spin-up: at speed


async def _frame_rate(url: str, token: str) -> float:
    """Frames per second one live client of the run received, first frame to last."""
    received: list[float] = []
    async with connect(url, additional_headers={"Authorization": f"Bearer {token}"}) as ws:
        async for text in ws:
            kind = json.loads(text)["type"]
            if kind == "frame":
                received.append(time.monotonic())
            elif kind == "end":
                break
    return (len(received) - 1) / (received[-1] - received[0]) if len(received) > 1 else 0.0


async def _watch_all(service: Service, runs: list[int], token: str) -> list[float]:
    base = service.url.replace("http", "ws")
    clients = (_frame_rate(f"{base}/api/v1/runs/{r}/live", token) for r in runs)
    return list(await asyncio.gather(*clients))


def four_benches() -> Iterator[Figure]:
    with tempfile.TemporaryDirectory(prefix="trackbench-lab-") as directory:
        service = Service(Path(directory), env={"TRACKBENCH_BENCHES": str(BENCHES)}).start()
        try:
            token = service.login("admin")
            with service.client("admin") as admin:
                benches = [wait_bench(admin, f"bench-{k + 1}") for k in range(BENCHES)]
                runs = []
                for bench in benches:
                    run_id = admin.post("/api/v1/runs", json=PAPER_STOP | {"bench_id": bench["id"]})
                    runs.append(run_id.json()["id"])
                    admin.post(f"/api/v1/runs/{runs[-1]}/launch").raise_for_status()
                rates = asyncio.run(_watch_all(service, runs, token))
                ended = [_ended(admin, r) for r in runs]
        finally:
            service.close()
    completed = sum(r["status"] == "completed" for r in ended)
    stalls = [r["summary"]["loop"]["stalls"] for r in ended]
    yield Figure(
        f"{BENCHES} benches at once, a paper stop each (lockstep): completed",
        completed,
        f"of {BENCHES}",
        BENCHES,
        better="higher",
        note=f"statuses {[r['status'] for r in ended]}; stalls per run {stalls}; "
        + "; ".join(
            f"run {r['id']}: {r['outcome_detail']}" for r in ended if r["status"] != "completed"
        ),
    )
    yield Figure(
        f"{BENCHES} benches at once: live frame rate, slowest bench",
        min(rates),
        "Hz",
        10.0,
        better="higher",
        note="per bench " + ", ".join(f"{rate:.1f}" for rate in rates) + " Hz (one client each)",
    )


def _ended(client, run_id: int) -> dict:  # type: ignore[no-untyped-def]
    while (run := client.get(f"/api/v1/runs/{run_id}").json())["status"] in ("created", "running"):
        time.sleep(0.5)
    return dict(run)


def link_cut() -> Iterator[Figure]:
    with tempfile.TemporaryDirectory(prefix="trackbench-lab-") as directory:
        root = Path(directory)
        service = Service(root / "service").start()
        proxy = Proxy(service.port)
        agent = AgentProcess(
            f"http://127.0.0.1:{proxy.port}", bench_token(service, "lab-agent"), root / "spool"
        )
        try:
            with service.client("admin") as admin:
                bench = wait_bench(admin, "lab-agent")
                created = admin.post("/api/v1/runs", json=TURNING | {"bench_id": bench["id"]})
                run_id = created.json()["id"]
                admin.post(f"/api/v1/runs/{run_id}/launch").raise_for_status()
                while (admin.get(f"/api/v1/runs/{run_id}").json()["progress"] or {}).get(
                    "elapsed_s", 0.0
                ) < CUT_AFTER_S:
                    time.sleep(0.2)
                proxy.cut()
                time.sleep(CUT_S)
                proxy.mend()
                run = _ended(admin, run_id)
                events = admin.get(f"/api/v1/runs/{run_id}/events").json()
        finally:
            log = agent.stop()
            proxy.close()
            service.close()
    yield from _cut_figures(run, events, log)


def _cut_figures(run: dict, events: list[dict], log: str) -> Iterator[Figure]:
    after = re.search(r"safe state ([\d.]+) ms after the service deadline", log)
    restored = [e for e in events if e["cause"] == "agent_link_restored"]
    yield Figure(
        f"agent link cut {CUT_S:.0f} s: safe state after the service deadline",
        float(after.group(1)) if after else float("inf"),
        "ms",
        50.0,
        note="the worker's SAFE_STATE (service_lost) event on the wall clock, minus the moment "
        "the service's silence passed the agent's 1 s timeout",
    )
    periods = run["summary"]["loop"]["periods"]
    yield Figure(
        f"agent link cut {CUT_S:.0f} s: samples missing after the link returned",
        periods - run["samples"],
        "samples",
        0,
        note=f"{run['samples']} stored of the {periods} periods the loop ran; run "
        f"{run['status']}; outage recorded as {restored[0]['value']:.1f} s"
        if restored
        else "no outage event",
    )


def figures() -> Iterator[Figure]:
    yield from four_benches()
    yield from link_cut()
