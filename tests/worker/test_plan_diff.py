"""The step diff of two plan versions: identical runs of steps stay out of it, an inserted or
deleted step is one change (not every step after it), and a changed step names each field."""

from __future__ import annotations

from trackbench.worker.plan import paper_plan, plan_body
from trackbench.worker.plan_diff import FieldChange, StepChange, plan_diff

PAPER = plan_body(paper_plan())


def edited(*edits: tuple[int, dict[str, object]]) -> dict[str, object]:
    steps = [dict(step) for step in PAPER["steps"]]
    for index, changes in edits:
        steps[index] |= changes
    return {**PAPER, "steps": steps}


def test_the_same_plan_has_no_changes():
    assert plan_diff(PAPER, plan_body(paper_plan())) == []


def test_a_changed_step_names_each_field_old_and_new_the_roads_by_part():
    road = {**PAPER["steps"][4]["road"], "alpha_deg": 5.0}
    diff = plan_diff(
        PAPER, edited((1, {"pressure_mpa": 1.5, "until_rpm": 100.0}), (4, {"road": road}))
    )
    assert diff == [
        StepChange(
            "changed",
            1,
            1,
            "brake",
            [FieldChange("pressure_mpa", 1.0, 1.5), FieldChange("until_rpm", 0.0, 100.0)],
        ),
        StepChange("changed", 4, 4, "brake", [FieldChange("road.alpha_deg", 0.0, 5.0)]),
    ]


def test_an_inserted_and_a_deleted_step_are_one_change_each():
    wait = {"kind": "wait", "duration_s": 2.0, "hold_pressure_mpa": 1.0, "timeout_s": 60.0}
    steps = list(PAPER["steps"])
    steps.insert(3, wait)
    del steps[-1]  # the last wait
    diff = plan_diff(PAPER, {**PAPER, "steps": steps})
    assert [(c.change, c.old_index, c.new_index, c.kind) for c in diff] == [
        ("added", None, 3, "wait"),
        ("removed", 26, None, "wait"),
    ]
    assert FieldChange("duration_s", None, 2.0) in diff[0].fields
    assert FieldChange("duration_s", 0.5, None) in diff[1].fields


def test_a_step_that_changes_kind_shows_its_kind_first():
    steps = list(PAPER["steps"])
    steps[2] = {"kind": "spin_up", "speed_rpm": 800.0, "settle_s": 0.5, "timeout_s": 60.0}
    (change,) = plan_diff(PAPER, {**PAPER, "steps": steps})
    assert (change.change, change.kind) == ("changed", "spin_up")
    assert change.fields[0] == FieldChange("kind", "wait", "spin_up")
    assert FieldChange("duration_s", 0.5, None) in change.fields
    assert FieldChange("speed_rpm", None, 800.0) in change.fields


def test_a_moved_step_is_one_move_and_an_edit_beside_it_stays_a_change():
    steps = list(PAPER["steps"])
    brake = steps.pop(4)  # the second stop's brake, on its road
    steps.insert(10, brake)
    steps[1] = {**steps[1], "pressure_mpa": 1.5}
    diff = plan_diff(PAPER, {**PAPER, "steps": steps})
    assert [(c.change, c.old_index, c.new_index, c.kind) for c in diff] == [
        ("changed", 1, 1, "brake"),
        ("moved", 4, 10, "brake"),
    ]
    assert diff[1].fields == []
