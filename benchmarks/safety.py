"""Bench safety (issue 12): the bench e-stop's latency on the bus, a hung worker, the service's
memory over a long paced run.

- E-stop: POST /benches/1/estop, timed from the request's start to the BENCH_STATUS frame with
  FaultEStop = 1 seen by an observer on the bench's bus; then the reset; PRESSES times, once on a
  quiet service and once while another client (a process of its own) creates and launches
  heavy plans (297 steps of distinct stops, each simulated for its estimate) over and over.
- Hung worker: SIGSTOP of the worker mid-brake, to FaultEStop = 1 on the bus.
- Memory: the service's resident set (VmRSS of its process) every RSS_EVERY_S over a paced run
  of RSS_RUN_S (`TRACKBENCH_BENCH_RSS_S` shortens it), from its first minute to its end.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import statistics
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from tests.api.test_lifecycle import _worker_pid
from tests.server import Service, open_service_bus, rss_mb

from benchmarks.report import Figure
from trackbench.bench.bus import BusConfig
from trackbench.bench.protocol import Protocol

PRESSES = 20
RESET = {"reason": "benchmark: the e-stop's latency"}
RSS_RUN_S = float(os.environ.get("TRACKBENCH_BENCH_RSS_S", "1800"))  # issue 12: 30 min
RSS_EVERY_S = 5.0
WAIT_S = 50.0  # the waits of the long plan: most of its time, the stops between them


class Observer:
    """A client of the bench's bus in a thread: when FaultEStop last went to 1 and to 0."""

    def __init__(self, config: BusConfig) -> None:
        self.bus = open_service_bus(config)
        self.protocol = Protocol()
        self.rose: float | None = None
        self.fell: float | None = None
        self._state = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            msg = self.bus.recv(0.05)
            if msg is None or msg.arbitration_id != self.protocol.frame_id("BENCH_STATUS"):
                continue
            state = int(self.protocol.decode(msg).signals["FaultEStop"])
            if state != self._state:
                now = time.perf_counter()
                self.rose, self.fell = (now, self.fell) if state else (self.rose, now)
                self._state = state

    def wait(self, state: int, since: float, timeout_s: float = 5.0) -> float:
        """perf_counter time FaultEStop became `state` after `since`."""
        end = time.perf_counter() + timeout_s
        while time.perf_counter() < end:
            at = self.rose if state else self.fell
            if at is not None and at >= since:
                return at
            time.sleep(0.001)
        raise TimeoutError(f"FaultEStop never became {state}")

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2)
        self.bus.shutdown()


def _heavy(url: str, token: str, stop: Any) -> None:
    """A client (its own process: it must not slow this one's observer) creating and launching
    heavy plans until `stop` is set (most launches meet the latched e-stop: a 409)."""
    steps = []
    for k in range(99):
        steps += [
            {"kind": "spin_up", "speed_rpm": 1400 + k, "timeout_s": 20},
            {"kind": "brake", "pressure_mpa": 1.0 + k / 50, "timeout_s": 20},
            {"kind": "wait", "duration_s": 0.1, "timeout_s": 20},
        ]
    with httpx.Client(base_url=url, timeout=120.0) as client:
        client.headers["Authorization"] = f"Bearer {token}"
        while not stop.is_set():
            run = client.post("/api/v1/runs", json={"plan": {"name": "heavy", "steps": steps}})
            client.post(f"/api/v1/runs/{run.json()['id']}/launch")


def _reset(tech: httpx.Client) -> None:
    """Reset the e-stop once a run the other client had started has ended (409 until then)."""
    while (r := tech.post("/api/v1/benches/1/estop/reset", json=RESET)).status_code == 409:
        time.sleep(0.2)
    r.raise_for_status()


def _free(tech: httpx.Client) -> None:
    """No run left on the bench (the other client's aborted), its e-stop not latched."""
    while (run := tech.get("/api/v1/benches/1").json()["status"]["current_run_id"]) is not None:
        tech.post(f"/api/v1/runs/{run}/abort")
        time.sleep(0.5)
    if tech.get("/api/v1/benches/1").json()["status"]["estop"]["latched"]:
        _reset(tech)


def estop_latency(service: Service, observer: Observer, heavy: bool) -> Figure:
    context = mp.get_context("spawn")
    stop = context.Event()
    token = service.login("tech")
    loaders = [
        context.Process(target=_heavy, args=(service.url, token, stop)) for _ in range(heavy)
    ]
    for loader in loaders:
        loader.start()
    time.sleep(3.0 * heavy)  # the loaders' imports done, their requests under way
    latencies = []
    try:
        with service.client("tech") as tech:
            for _ in range(PRESSES):
                start = time.perf_counter()
                tech.post("/api/v1/benches/1/estop").raise_for_status()
                latencies.append(observer.wait(1, start) - start)
                reset = time.perf_counter()
                _reset(tech)
                observer.wait(0, reset, timeout_s=60.0)
    finally:
        stop.set()
        for loader in loaders:
            loader.join()
        with service.client("tech") as tech:
            _free(tech)
    ms = np.array(latencies) * 1e3
    return Figure(
        "bench e-stop → FaultEStop on the bus, p99"
        + (", another client launching heavy plans" if heavy else ""),
        float(np.percentile(ms, 99)),
        "ms",
        50,
        note=f"{PRESSES} presses, median {np.median(ms):.1f} ms, max {ms.max():.1f} ms",
    )


def hung_worker(service: Service, observer: Observer) -> Figure:
    with service.client("tech") as tech:
        since = time.time()
        run = tech.post("/api/v1/runs", json={"plan": "paper", "stops": [1]}).json()["id"]
        tech.post(f"/api/v1/runs/{run}/launch").raise_for_status()
        while (tech.get(f"/api/v1/runs/{run}").json()["progress"] or {}).get(
            "step_kind"
        ) != "brake":
            time.sleep(0.1)
        pid = _worker_pid(service, since)
        stopped = time.perf_counter()
        os.kill(pid, signal.SIGSTOP)
        latency = observer.wait(1, stopped, timeout_s=10.0) - stopped
        while tech.get(f"/api/v1/runs/{run}").json()["status"] == "running":
            time.sleep(0.2)
        tech.post("/api/v1/benches/1/estop/reset", json=RESET).raise_for_status()
    return Figure(
        "worker hung (SIGSTOP) mid-brake → bench e-stopped",
        latency * 1e3,
        "ms",
        1000,
        note="SIGSTOP to FaultEStop = 1 on the bus; the run ends failed (worker_hung)",
    )


def memory(service: Service) -> Figure:
    stops = max(1, round(RSS_RUN_S / (WAIT_S + 14.0)))  # a 1 MPa stop takes ≈ 14 s with spin-up
    steps = [
        step
        for _ in range(stops)
        for step in (
            {"kind": "spin_up", "speed_rpm": 1500},
            {"kind": "brake", "pressure_mpa": 1.0},
            {"kind": "wait", "duration_s": WAIT_S},
        )
    ]
    assert service.proc is not None
    samples: list[tuple[float, float]] = []
    with service.client("tech") as tech:
        run = tech.post("/api/v1/runs", json={"plan": {"name": "long", "steps": steps}}).json()
        tech.post(f"/api/v1/runs/{run['id']}/launch").raise_for_status()
        start = time.monotonic()
        while tech.get(f"/api/v1/runs/{run['id']}").json()["status"] == "running":
            samples.append((time.monotonic() - start, rss_mb(service.proc.pid)))
            time.sleep(RSS_EVERY_S)
        status = tech.get(f"/api/v1/runs/{run['id']}").json()["status"]
    after_warmup = [mb for t, mb in samples if t >= 60.0] or [mb for _, mb in samples]
    growth = max(after_warmup) - after_warmup[0]
    span = samples[-1][0] if samples else 0.0
    return Figure(
        f"service memory growth over a {span / 60:.0f} min paced run",
        growth,
        "MB",
        50,
        note=f"VmRSS {after_warmup[0]:.0f} → max {max(after_warmup):.0f} MB after the first"
        f" minute, median {statistics.median(after_warmup):.0f} MB; {stops} stops; run {status}",
    )


def figures() -> Iterator[Figure]:
    with tempfile.TemporaryDirectory(prefix="trackbench-bench-") as directory:
        service = Service(Path(directory)).start()
        try:
            service.add_users()
            with service.client("tech") as tech:
                config = BusConfig.parse(tech.get("/api/v1/benches/1").json()["bus"])
            observer = Observer(config)
            try:
                yield estop_latency(service, observer, heavy=False)
                yield estop_latency(service, observer, heavy=True)
                yield hung_worker(service, observer)
            finally:
                observer.close()
            yield memory(service)
        finally:
            service.close()
