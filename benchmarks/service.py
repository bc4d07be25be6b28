"""The service (issues 5, 11, 15): reduced run data over HTTP; live latency, 20 clients, a 1 kHz
run; the loop beside 200 parallel logins.

The live run is on the twin's lockstep clock paced to real time (the service's default), once on
a quiet machine and once beside a CPU hog: how far behind the bench the clients are, and what
the loop's own figures were meanwhile.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import json
import statistics
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from tests.server import Service
from websockets.asyncio.client import connect

from benchmarks.report import Figure, cpu_hog
from benchmarks.store import stored_run

RUN_S = 60  # issue 5: "a 60 s run reduced to 2 000 points per channel"
POINTS = 2000
REPEATS = 30
CLIENTS = 20
LOGINS = 200  # issue 15: "200 parallel logins during a 1 kHz run"
LIVE_PLAN = {"plan": "paper", "stops": [1, 2]}  # ≈ 27 s at 1 kHz, lockstep paced


def reduced_query(service: Service, run_id: int) -> Figure:
    times = []
    with service.client("admin") as client:
        for _ in range(REPEATS + 1):
            start = time.perf_counter()
            r = client.get(f"/api/v1/runs/{run_id}/data", params={"points": POINTS})
            times.append(time.perf_counter() - start)
            assert r.status_code == 200 and len(r.json()["t_s"]) == POINTS
    times = times[1:]  # the first warms the page cache
    p99 = float(np.percentile(times, 99))
    return Figure(
        f"{RUN_S} s run → {POINTS} points × all channels (HTTP)",
        statistics.median(times) * 1e3,
        "ms",
        100.0,
        note=f"median of {REPEATS}; p99 {p99 * 1e3:.1f} ms; 25 channels, JSON",
    )


async def _client(url: str, token: str, latencies: list[float], rates: list[float]) -> None:
    received: list[float] = []
    async with connect(url, additional_headers={"Authorization": f"Bearer {token}"}) as ws:
        async for text in ws:
            message = json.loads(text)
            if message["type"] == "frame":
                received.append(time.time())
                latencies.append(received[-1] - message["wall_s"])
            elif message["type"] == "end":
                break
    if len(received) > 1:
        rates.append((len(received) - 1) / (received[-1] - received[0]))


async def _watch(service: Service, run_id: int, token: str) -> tuple[list[float], list[float]]:
    url = service.url.replace("http", "ws") + f"/api/v1/runs/{run_id}/live"
    latencies: list[float] = []
    rates: list[float] = []
    await asyncio.gather(*(_client(url, token, latencies, rates) for _ in range(CLIENTS)))
    return latencies, rates


def live(service: Service, hogged: bool) -> Iterator[Figure]:
    token = service.login("admin")
    beside = ", beside a CPU hog" if hogged else ""
    with service.client("admin") as client, cpu_hog() if hogged else contextlib.nullcontext():
        run_id = client.post("/api/v1/runs", json=LIVE_PLAN).json()["id"]
        client.post(f"/api/v1/runs/{run_id}/launch").raise_for_status()
        latencies, rates = asyncio.run(_watch(service, run_id, token))
        while (run := client.get(f"/api/v1/runs/{run_id}").json())["status"] == "running":
            time.sleep(0.2)
    ms = np.array(latencies) * 1e3
    yield Figure(
        f"live: behind the bench p95, {CLIENTS} clients{beside}",
        float(np.percentile(ms, 95)),
        "ms",
        1000.0 if hogged else 250.0,
        note=f"median {np.median(ms):.0f} ms, p99 {np.percentile(ms, 99):.0f} ms;"
        " sample handed on → client",
    )
    if not hogged:
        yield Figure(
            f"live latency p99, {CLIENTS} clients, 1 kHz run",
            float(np.percentile(ms, 99)),
            "ms",
            200.0,
        )
        yield Figure(
            "live frame rate per client",
            min(rates),
            "Hz",
            20.0,
            better="higher",
            note=f"slowest of {len(rates)} clients; {len(latencies)} frames; run {run['status']}",
        )
    yield from _loop_figures(run)


def logins(service: Service) -> Iterator[Figure]:
    """The loop while LOGINS wrong passwords arrive at once (issue 15's attack): the throttle
    answers most with 429 before any hashing, the rest share two argon2 slots."""
    with service.client("admin") as client:
        run_id = client.post("/api/v1/runs", json=LIVE_PLAN).json()["id"]
        client.post(f"/api/v1/runs/{run_id}/launch").raise_for_status()
        time.sleep(2.0)  # the run under way
        with concurrent.futures.ThreadPoolExecutor(max_workers=50) as pool:
            codes = list(pool.map(lambda _: _wrong_login(service), range(LOGINS)))
        while (run := client.get(f"/api/v1/runs/{run_id}").json())["status"] == "running":
            time.sleep(0.2)
    yield Figure(
        f"{LOGINS} parallel wrong logins beside a 1 kHz run: answered 429",
        100.0 * codes.count(429) / LOGINS,
        "%",
        75.0,
        better="higher",
        note=f"the rest 401 ({codes.count(401)}); run {run['status']}",
    )
    yield from _loop_figures(run)


def _wrong_login(service: Service) -> int:
    return httpx.post(
        f"{service.url}/api/v1/auth/login",
        json={"username": "admin", "password": "wrong"},
        timeout=60.0,
    ).status_code


def _loop_figures(run: dict[str, Any]) -> Iterator[Figure]:
    """The loop's own figures from a run's summary, beside what the service did meanwhile."""
    loop = run["summary"].get("loop", {})
    periods = loop.get("periods") or 1
    yield Figure(
        f"… meanwhile the loop ({loop.get('clock')}): period error p99",
        float(loop.get("period_error_p99_us") or float("nan")),
        "µs",
        200.0,
    )
    yield Figure(
        "… meanwhile the loop: stalls (periods begun a period late)",
        100.0 * (loop.get("stalls") or 0) / periods,
        "%",
        0.1,
        note=f"{loop.get('stalls')} of {periods} periods, longest"
        f" {1e3 * (loop.get('longest_stall_s') or 0):.1f} ms; run {run['status']}",
    )


def figures() -> Iterator[Figure]:
    with tempfile.TemporaryDirectory() as folder:
        data_dir = Path(folder)
        run_id = stored_run(data_dir, RUN_S, seed=5)
        service = Service(data_dir).start()
        try:
            yield reduced_query(service, run_id)
            yield from live(service, hogged=False)
            yield from live(service, hogged=True)
            yield from logins(service)
        finally:
            service.close()
