"""Short plans the tests run on the twin (a second or two of bench time each)."""

from __future__ import annotations

from trackbench.worker.plan import parse_plan

# spin up to 600 rpm, brake at 2 MPa to rest, wait: ≈ 2 s of bench time
SHORT = parse_plan(
    {
        "name": "short",
        "steps": [
            {"kind": "spin_up", "speed_rpm": 600, "settle_s": 0.2},
            {"kind": "brake", "pressure_mpa": 2.0},
            {"kind": "wait", "duration_s": 0.2},
        ],
    }
)
