"""Waiting on runs of a real service."""

from __future__ import annotations

import time
from typing import Any

import httpx

# spin up to 1500 rpm, brake at 1 MPa, wait: ≈ 14 s of bench time, on the twin's lockstep clock
# (the service's default), so a stall of this machine pauses the run instead of failing it
FIRST_STOP = {"plan": "paper", "stops": [1]}


def create(client: httpx.Client, **body: Any) -> int:
    r = client.post("/api/v1/runs", json=body or FIRST_STOP)
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


def launch(client: httpx.Client, **body: Any) -> int:
    run_id = create(client, **body)
    r = client.post(f"/api/v1/runs/{run_id}/launch")
    assert r.status_code == 202, r.text
    return run_id


def wait_until(
    client: httpx.Client, run_id: int, done: Any, timeout_s: float = 90.0
) -> dict[str, Any]:
    """Poll the run until `done(run)` holds."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        run = client.get(f"/api/v1/runs/{run_id}").json()
        if done(run):
            return dict(run)
        time.sleep(0.25)
    raise AssertionError(f"run {run_id} never got there: {run}")


def wait_end(client: httpx.Client, run_id: int, timeout_s: float = 90.0) -> dict[str, Any]:
    return wait_until(
        client, run_id, lambda r: r["status"] not in ("created", "starting", "running"), timeout_s
    )
