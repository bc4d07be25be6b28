"""Test plans: the built-in paper plan, JSON plans, and every bad plan named by its field."""

from __future__ import annotations

import json

import pytest

from trackbench.contracts.plans import PlanError, Step
from trackbench.worker.plan import load_plan, paper_plan, parse_plan, parse_step, step_defaults


def test_paper_plan_is_section_5_3():
    plan = paper_plan()
    stops = plan.stops
    assert len(stops) == 9
    assert [(s.road.kind, s.pressure_mpa) for s in stops] == [
        (road, p) for road in ("horizontal", "longitudinal", "lateral") for p in (1.0, 2.0, 3.0)
    ]
    assert {s.until_rpm for s in stops} == {0.0}
    spin_ups = [s for s in plan.steps if s.kind == "spin_up"]
    assert len(spin_ups) == 9 and {s.speed_rpm for s in spin_ups} == {1500.0}
    assert stops[-1].road.beta_deg == 10.0 and stops[3].road.alpha_deg == 10.0


def test_a_json_plan(tmp_path):
    path = tmp_path / "short.json"
    path.write_text(
        json.dumps(
            {
                "name": "short",
                "steps": [
                    {"kind": "spin_up", "speed_rpm": 800},
                    {
                        "kind": "brake",
                        "pressure_mpa": 1.5,
                        "road": {"phi": [0.3, 0.7], "alpha_deg": 4, "beta_deg": 3},
                    },
                    {"kind": "wait", "duration_s": 2},
                ],
            }
        )
    )
    plan = load_plan(str(path))
    assert plan.name == "short"
    assert plan.stops[0].road.kind == "combined" and plan.stops[0].pressure_mpa == 1.5
    assert plan.steps[0].speed_rpm == 800.0


@pytest.mark.parametrize(
    ("plan", "field"),
    [
        ({"steps": []}, "steps"),
        ({"steps": [{"kind": "spin_up"}]}, "steps"),
        ({"steps": [{"kind": "fly"}]}, "steps[0].kind"),
        ({"steps": [{"kind": "brake", "pressure_mpa": -1}]}, "steps[0].pressure_mpa"),
        ({"steps": [{"kind": "brake", "pressure_mpa": "high"}]}, "steps[0].pressure_mpa"),
        ({"steps": [{"kind": "brake", "speed_rpm": 100}]}, "steps[0].speed_rpm"),
        ({"steps": [{"kind": "brake", "road": {"phi": [0.9, 0.2]}}]}, "steps[0].road.phi"),
        (
            {"steps": [{"kind": "spin_up", "speed_rpm": 9000}, {"kind": "brake"}]},
            "steps[0].speed_rpm",
        ),
        ({"name": "x", "stepz": []}, "stepz"),
    ],
)
def test_bad_plans_name_the_field(plan, field):
    with pytest.raises(PlanError) as info:
        parse_plan(plan)
    assert info.value.field == field


def test_an_unknown_plan_name_is_a_clear_error():
    with pytest.raises(PlanError, match="built-in plan"):
        load_plan("nonexistent-plan")


def test_a_new_step_of_each_kind_is_steps_defaults_and_parses_back():
    """GET /constants hands these to the plan editor as its new steps."""
    for kind, body in step_defaults().items():
        assert body["kind"] == kind and parse_step(body, "step") == Step(kind)
    assert set(step_defaults()["brake"]) == {
        "kind",
        "pressure_mpa",
        "until_rpm",
        "road",
        "timeout_s",
    }
