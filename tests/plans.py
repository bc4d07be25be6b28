"""Short plans the tests run on the twin (a second or two of bench time each)."""

from __future__ import annotations

from typing import Any

from trackbench.worker.plan import parse_plan


def short_body(wait_s: float = 0.2) -> dict[str, Any]:
    """Spin up to 600 rpm, brake at 2 MPa to rest, wait: ≈ 2 s of bench time and the wait (a
    plan body, as POST /runs takes it)."""
    return {
        "name": "short",
        "steps": [
            {"kind": "spin_up", "speed_rpm": 600, "settle_s": 0.2},
            {"kind": "brake", "pressure_mpa": 2.0},
            {"kind": "wait", "duration_s": wait_s},
        ],
    }


SHORT = parse_plan(short_body())


def slow_stop_body() -> dict[str, Any]:
    """Spin up to 900 rpm, brake at 1 MPa to rest (≈ 3 s, long enough to hold it), wait."""
    return {
        "name": "slow stop",
        "steps": [
            {"kind": "spin_up", "speed_rpm": 900, "settle_s": 0.2},
            {"kind": "brake", "pressure_mpa": 1.0},
            {"kind": "wait", "duration_s": 0.2},
        ],
    }
