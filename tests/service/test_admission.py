"""What a run must satisfy to be made and to start (in-process: no service, no bench)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from trackbench.contracts.verdict import run_verdict
from trackbench.service.admission import (
    BYTES_PER_SAMPLE,
    BusyError,
    CapError,
    Caps,
    check_caps,
    check_room,
    plan_time_s,
    record_bytes,
)
from trackbench.worker.plan import paper_plan, parse_plan


def plan_of(steps: int, timeout_s: float = 60.0):
    body = [{"kind": "brake", "timeout_s": timeout_s}] + [
        {"kind": "wait", "timeout_s": timeout_s} for _ in range(steps - 1)
    ]
    return parse_plan({"name": "p", "steps": body})


def test_the_caps_bound_steps_and_plan_time_and_name_the_bound():
    caps = Caps(plan_s=600.0, plan_steps=10)
    check_caps(plan_of(10), caps)  # 600 s, 10 steps: at the caps
    with pytest.raises(CapError, match="at most 10 steps") as steps:
        check_caps(plan_of(11), caps)
    assert steps.value.field == "plan.steps"
    with pytest.raises(CapError, match="add up to 610 s; the service's cap on plan time is 600 s"):
        check_caps(plan_of(10, 61.0), caps)


def test_a_plan_records_at_most_its_timeouts_and_the_safe_state():
    plan = paper_plan()
    assert plan_time_s(plan) == 27 * 60.0
    assert record_bytes(plan, 0.001) == int((27 * 60.0 + 30.0) * 1000 * BYTES_PER_SAMPLE)


def test_no_launch_without_room_on_the_disk(tmp_path: Path, monkeypatch):
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(shutil, "disk_usage", lambda _: usage._replace(free=10_000_000))
    with pytest.raises(BusyError, match="has 10 MB free; this plan may record up to 378 MB"):
        check_room(tmp_path, paper_plan(), 0.001)
    check_room(tmp_path, plan_of(1, 1.0), 0.01)  # 31 s at 100 Hz: 0.7 MB


@pytest.mark.parametrize(
    ("status", "stops", "verdict"),
    [
        ("completed", ["pass", "pass"], "pass"),
        ("completed", ["pass", "fail"], "fail"),
        ("aborted", ["pass"], "incomplete"),
        ("aborted", ["fail"], "fail"),
        ("failed", [], "incomplete"),
        ("completed", [], "no verdict"),
    ],
)
def test_one_verdict_rule(status, stops, verdict):
    assert run_verdict(status, stops) == verdict
