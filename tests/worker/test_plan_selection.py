"""Plans as stored JSON, cut to some of their stops; limits with overrides; step estimates."""

from __future__ import annotations

import itertools

import pytest

from trackbench.contracts.plans import PlanError
from trackbench.loadsim.plant import Bench
from trackbench.physics.brakes import BrakeSystem
from trackbench.physics.parameters import Vehicle
from trackbench.physics.validation import ParameterError
from trackbench.service.progress import remaining_s, step_estimates_s
from trackbench.worker.plan import paper_plan, parse_plan, plan_body, select_stops
from trackbench.worker.run import dry_run
from trackbench.worker.safety import default_limits, with_overrides


def test_a_plan_body_reads_back_as_the_same_plan():
    plan = paper_plan()
    assert parse_plan(plan_body(plan), plan.name) == plan


def test_selected_stops_keep_their_spin_up_and_the_wait_after():
    plan = select_stops(paper_plan(), [2, 9])
    assert [s.kind for s in plan.steps] == ["spin_up", "brake", "wait"] * 2
    assert [(s.road.kind, s.pressure_mpa) for s in plan.stops] == [
        ("horizontal", 2.0),
        ("lateral", 3.0),
    ]
    with pytest.raises(PlanError, match="from 1 to 9"):
        select_stops(paper_plan(), [10])


def test_limit_overrides_change_only_what_they_name_and_name_bad_fields():
    limits = with_overrides(default_limits(Bench()), {"overspeed": {"critical": 2000}})
    overspeed = next(lim for lim in limits if lim.name == "overspeed")
    assert (overspeed.warning, overspeed.critical) == (1700.0, 2000.0)
    for overrides, field in (
        ({"nope": {}}, "nope"),
        ({"overspeed": {"colour": 1}}, "overspeed.colour"),
        ({"overspeed": {"warning": float("nan")}}, "overspeed.warning"),
        ({"overspeed": {"warning": 5000}}, "overspeed.warning"),
    ):
        with pytest.raises(ParameterError) as caught:
            with_overrides(default_limits(Bench()), overrides)
        assert caught.value.field == field


def test_step_estimates_match_a_dry_run_within_a_third():
    plan = select_stops(paper_plan(), [1])
    estimates = step_estimates_s(plan, Vehicle(), BrakeSystem(), Bench())
    result = dry_run(plan)
    starts = [e.t_s for e in result.events if e.kind == "step"] + [
        next(e.t_s for e in result.events if e.kind == "safe_state")
    ]
    measured = [b - a for a, b in itertools.pairwise(starts)]
    for estimate, actual in zip(estimates, measured, strict=True):
        assert estimate == pytest.approx(actual, rel=0.34)
    assert remaining_s(estimates, 0, 0.0) == pytest.approx(sum(estimates))
    assert remaining_s(estimates, 2, 10.0) == 0.0
