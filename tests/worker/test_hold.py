"""Hold and resume (worker/hold.py): the brakes on and the spindles to rest, the plan's time
standing, the interrupted step repeated, an interrupted stop not scored; e-stops and faults first.

The loops run on the in-process wire in lockstep, stepped by the test: the same numbers on any
host, and a held minute costs a fraction of one.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.plans import SHORT
from tests.worker.test_run import lockstep_loop, run_to_end
from trackbench.analysis.stops import analyse_run
from trackbench.bench.twin_model import TwinModel
from trackbench.contracts.channels import COLUMN
from trackbench.contracts.plans import Plan, Step, StopWindow
from trackbench.physics.brakes import RPM_PER_RAD_S
from trackbench.worker import execute as execute_module
from trackbench.worker import loop as loop_module
from trackbench.worker.execute import execute
from trackbench.worker.hold import resume_index, unscored_stops
from trackbench.worker.link import in_process_bench
from trackbench.worker.loop import BenchLoop
from trackbench.worker.plan import parse_plan
from trackbench.worker.settings import LoopSettings

SPIN, BRAKE, WAIT = Step("spin_up"), Step("brake"), Step("wait")


def holds(loop: BenchLoop) -> list[tuple[float, str, str]]:
    return [(e.t_s, e.cause, e.detail) for e in loop.events if e.kind == "hold"]


class Operator:
    """Holds the loop when `when(loop)` first holds, resumes it `held_s` of bench time later."""

    def __init__(self, when, held_s: float) -> None:
        self.when, self.held_s = when, held_s
        self.held_at: float | None = None

    def __call__(self, loop: BenchLoop) -> None:
        t = loop.recorder.samples * loop.settings.period_s
        if self.held_at is None and self.when(loop):
            loop.hold()
            self.held_at = t
        elif self.held_at is not None and t - self.held_at >= self.held_s:
            loop.resume()


def braking_at(rpm: float):
    """True once the brake step runs and the left spindle is below `rpm`."""

    def when(loop: BenchLoop) -> bool:
        pair = loop._pair
        return pair is not None and pair.target_speed_left * RPM_PER_RAD_S < rpm

    return when


def test_resume_repeats_a_brake_from_its_spin_ups_and_other_steps_alone():
    plan = Plan("p", (SPIN, SPIN, BRAKE, WAIT, BRAKE, SPIN, BRAKE, WAIT))
    assert [resume_index(plan, k) for k in range(8)] == [0, 1, 0, 3, 0, 5, 5, 7]
    assert resume_index(Plan("q", (BRAKE, WAIT)), 0) == 0  # no spin-up: the brake alone


def test_the_stops_a_resume_repeats_are_unscored_and_named_with_their_samples():
    plan = Plan("p", (SPIN, BRAKE, WAIT, SPIN, BRAKE, WAIT))
    stops = [StopWindow(1, BRAKE, 100, 900), StopWindow(4, BRAKE, 1500, 1700)]
    kept, clause = unscored_stops(plan, stops, 4)
    assert kept == stops[:1]
    assert clause == "; stop 2 unscored (samples 1500–1700), repeated on resume"
    assert unscored_stops(plan, stops, 5) == (stops, "")  # a wait: no stop repeated


def test_a_hold_while_braking_brakes_to_rest_and_the_resumed_stop_is_the_scored_one():
    loop, chunks = lockstep_loop(SHORT)
    run_to_end(loop, Operator(braking_at(400.0), held_s=3.0))
    assert loop.outcome == "completed"
    (hold, held, resume) = holds(loop)
    assert hold[1] == "hold" and "step 2 (brake at 2 MPa" in hold[2]
    assert "stop 1 unscored (samples " in hold[2]
    assert held[1] == "held" and resume[1] == "resume"
    assert "step 1 again from its start" in resume[2]
    data = np.concatenate(chunks)
    t = data[:, COLUMN["t_s"]]
    during = (t > hold[0] + 0.002) & (t <= resume[0])
    assert np.all(data[during, COLUMN["motor_cmd_nm_left"]] == 0.0)
    assert np.all(data[during, COLUMN["pressure_cmd_mpa_left"]] > 0.0)
    at_held = np.searchsorted(t, held[0])
    assert data[at_held, COLUMN["speed_rpm_left"]] < 1.0
    steps = [(e.t_s, e.cause) for e in loop.events if e.kind == "step"]
    assert [cause for _, cause in steps] == ["spin_up", "brake", "spin_up", "brake", "wait"]
    # one stop scored: the repeat, from the full entry speed after the resume
    (stop,) = loop.stops
    assert t[stop.first_sample] > resume[0]
    assert stop.initial_speed_rpm == pytest.approx(600, abs=10)
    (result,) = analyse_run(data, loop.stops, loop.settings)
    assert result.road == "horizontal" and result.pressure_mpa == 2.0
    assert loop.held_s == pytest.approx(resume[0] - hold[0], abs=1e-9)


def test_the_plans_time_stands_while_held_a_step_outlasting_its_timeout_in_a_hold_resumes():
    body = {
        "name": "t",
        "steps": [
            {"kind": "spin_up", "speed_rpm": 600, "timeout_s": 5.0},
            {"kind": "brake", "pressure_mpa": 2.0},
        ],
    }
    loop, _ = lockstep_loop(parse_plan(body))
    run_to_end(
        loop,
        Operator(lambda loop: loop.step_index == 0 and loop.recorder.samples > 300, held_s=8.0),
    )
    assert loop.outcome == "completed", loop.events[-2:]
    assert [e.cause for e in loop.events if e.kind == "identified"] == ["shaft"]


def test_a_resume_ordered_before_rest_waits_for_it():
    loop, _ = lockstep_loop(SHORT)
    orders: dict[str, float] = {}

    def early(loop: BenchLoop) -> None:
        t = loop.recorder.samples * loop.settings.period_s
        if "hold" not in orders and braking_at(500.0)(loop):
            loop.hold()
            orders["hold"] = t
        elif "hold" in orders and "resume" not in orders and t > orders["hold"] + 0.01:
            loop.resume()
            orders["resume"] = t

    run_to_end(loop, early)
    (_, held, resume) = holds(loop)
    assert orders["resume"] < held[0] <= resume[0]
    assert loop.outcome == "completed"


def test_an_estop_in_a_hold_takes_precedence_and_ends_the_run():
    loop, _ = lockstep_loop(SHORT)
    hold_then_estop = Operator(braking_at(450.0), held_s=1e9)

    def operator(loop: BenchLoop) -> None:
        hold_then_estop(loop)
        if holds(loop) and holds(loop)[-1][1] == "held":
            loop.estop()

    run_to_end(loop, operator)
    assert loop.outcome == "aborted"
    assert [e.cause for e in loop.events if e.kind == "safe_state"] == ["operator"]
    assert loop.stops == []  # the interrupted stop is never scored


def test_a_hold_longer_than_its_bound_ends_the_run_with_a_controlled_stop(monkeypatch):
    monkeypatch.setattr(loop_module, "HOLD_MAX_S", 2.0)
    loop, _ = lockstep_loop(SHORT)
    run_to_end(loop, Operator(braking_at(450.0), held_s=1e9))
    assert loop.outcome == "aborted"
    (safe,) = [e for e in loop.events if e.kind == "safe_state"]
    assert safe.cause == "abort" and "held for over 2 s" in safe.detail


def test_a_resume_unheld_and_a_hold_in_the_safe_state_change_nothing():
    loop, _ = lockstep_loop(SHORT)

    def operator(loop: BenchLoop) -> None:
        loop.resume()  # never held: nothing to resume
        if loop._safe_since is not None:  # the plan's end under way: nothing to hold
            loop.hold()

    run_to_end(loop, operator)
    assert holds(loop) == [] and loop.outcome == "completed"


def test_the_runs_budget_does_not_count_its_holds(monkeypatch):
    """A budget of 12 s against a run of ≈ 10 s bench time and an 8 s hold: completed."""
    monkeypatch.setattr(execute_module, "loop_budget_s", lambda plan: 12.0)
    settings = LoopSettings()
    link, _ = in_process_bench(settings.period_s, settings.seed, TwinModel())
    operator = Operator(braking_at(400.0), held_s=8.0)
    loop, _ = execute(SHORT, link, settings, lambda chunk, loop: operator(loop), pacer=None)
    assert loop.outcome == "completed", [e.detail for e in loop.events[-3:]]
    assert loop.held_s >= 8.0 and loop.recorder.samples * settings.period_s > 12.0 + 4.0
