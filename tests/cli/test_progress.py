"""The terminal's progress line (cli/progress.py): which stop a step belongs to, time left."""

from __future__ import annotations

from trackbench.cli.progress import clock, progress_line
from trackbench.worker.plan import paper_plan, select_stops

PLAN = select_stops(paper_plan(), [1, 4])  # spin up, brake, wait; twice
ESTIMATES = [10.0, 12.0, 2.0, 10.0, 12.0, 2.0]


def test_a_spin_up_prepares_the_next_stop_and_a_wait_follows_the_last():
    kinds = [step.kind for step in PLAN.steps]
    assert kinds == ["spin_up", "brake", "wait"] * 2
    stops = [progress_line(PLAN, ESTIMATES, k, 0.0, 0.0).split(" · ")[0] for k in range(6)]
    assert stops == ["stop 1 of 2"] * 3 + ["stop 2 of 2"] * 3


def test_time_left_is_the_rest_of_the_step_and_every_later_one():
    line = progress_line(PLAN, ESTIMATES, 1, 14.0, 10.0)  # 4 s into the first brake
    assert line == "stop 1 of 2 · step 2 of 6 (brake) · 0:14 elapsed, ≈ 0:34 left"
    assert progress_line(PLAN, ESTIMATES, 5, 60.0, 58.0).endswith("1:00 elapsed, ≈ 0:00 left")
    assert (clock(0.4), clock(59.6), clock(3599.0)) == ("0:00", "1:00", "59:59")
