"""The plan routes in process (issue 18, the plan editor): each save a new version, the old ones
kept and diffable; the built-in plan read-only; every step's fault a 422 naming its field by the
worker's own rules, from a save and from the editor's check alike, with nothing written."""

from __future__ import annotations

from typing import Any

import pytest

from tests.plans import short_body
from tests.routes.conftest import Api

pytestmark = pytest.mark.api


def body(**changes: Any) -> dict[str, Any]:
    """The short plan named "mine", its brake step (index 1) changed."""
    plan = short_body()
    plan["name"] = "mine"
    plan["steps"][1] |= changes
    return plan


def put(api: Api, user: str, plan: dict[str, Any]):  # type: ignore[no-untyped-def]
    return api.client.put(f"/api/v1/plans/{plan['name']}", headers=api.as_(user), json=plan)


def fields(answer) -> list[tuple[str, str]]:  # type: ignore[no-untyped-def]
    """(dotted field, message) of each entry of a 422."""
    assert answer.status_code == 422, answer.text
    return [(".".join(map(str, e["loc"][1:])), e["msg"]) for e in answer.json()["detail"]]


def test_each_save_is_a_new_version_and_the_old_ones_stay(api: Api):
    first = put(api, "tech", body())
    assert first.status_code == 200 and first.json()["version"] == 1
    assert put(api, "tech", body()).json()["version"] == 1  # no edit, no version
    second = put(api, "tech", body(pressure_mpa=3.0)).json()
    assert second["version"] == 2 and second["body"]["steps"][1]["pressure_mpa"] == 3.0
    versions = api.get("tech", "/plans/mine/versions").json()
    assert [(v["version"], v["created_by"], v["stops"]) for v in versions] == [
        (2, "tech:test", 1),
        (1, "tech:test", 1),
    ]
    old = api.get("tech", "/plans/mine/versions/1").json()
    assert old["body"]["steps"][1]["pressure_mpa"] == 2.0
    assert api.get("tech", "/plans/mine/versions/3").status_code == 404
    listed = {p["name"]: p["version"] for p in api.get("boss", "/plans").json()}
    assert listed == {"paper": 1, "mine": 2}


def test_the_paper_plan_is_built_in_and_read_only(api: Api):
    paper = api.get("tech", "/plans/paper").json()
    assert paper["builtin"] and paper["version"] == 1 and paper["stops"] == 9
    refused = put(api, "admin", {**paper["body"], "name": "paper"})
    assert refused.status_code == 409 and "built in" in refused.json()["detail"]
    copy = put(api, "tech", {**paper["body"], "name": "paper copy"}).json()
    assert copy["version"] == 1 and not copy["builtin"] and copy["stops"] == 9
    assert [v["version"] for v in api.get("tech", "/plans/paper/versions").json()] == [1]


def test_anothers_plan_is_theirs_or_an_admins_to_change(api: Api):
    assert put(api, "tech", body()).status_code == 200
    refused = put(api, "tech2", body(pressure_mpa=3.0))
    assert refused.status_code == 403 and "tech:test's" in refused.json()["detail"]
    assert put(api, "admin", body(pressure_mpa=3.0)).json()["version"] == 2
    assert put(api, "boss", body(pressure_mpa=4.0)).status_code == 403  # a manager reads


def test_every_fault_of_a_plan_is_named_and_nothing_is_saved(api: Api):
    plan = body(pressure_mpa=12.0)
    plan["steps"][0]["speed_rpm"] = -5
    for answer in (put(api, "tech", plan), api.post("tech", "/plans/validate", json=plan)):
        assert fields(answer) == [
            ("steps[0].speed_rpm", "expected a number in [1, 3000], got -5"),
            ("steps[1].pressure_mpa", "expected a number in [0, 10], got 12.0"),
        ]
        assert answer.json()["message"].startswith("body.steps[0].speed_rpm: expected")
    no_brake = {"name": "mine", "steps": [{"kind": "wait"}]}
    assert fields(api.post("tech", "/plans/validate", json=no_brake)) == [
        ("steps", "expected at least one brake step")
    ]
    road = body(road={"phi": [0.9, 0.2]})
    assert fields(put(api, "tech", road))[0][0] == "steps[1].road.phi"
    assert api.get("tech", "/plans/mine").status_code == 404
    assert [p["name"] for p in api.get("tech", "/plans").json()] == ["paper"]


def test_the_editors_check_answers_the_plan_as_it_would_be_saved(api: Api):
    answer = api.post("tech", "/plans/validate", json=body())
    assert answer.status_code == 200, answer.text
    checked = answer.json()
    assert checked["steps"] == 3 and checked["stops"] == 1
    assert checked["body"]["steps"][1]["until_rpm"] == 0.0  # every key written out
    assert api.post("boss", "/plans/validate", json=body()).status_code == 403
    assert api.get("tech", "/plans/mine").status_code == 404


def test_the_diff_of_two_versions_names_each_step_and_field(api: Api):
    put(api, "tech", body())
    plan = body(pressure_mpa=3.0)
    plan["steps"].append({"kind": "wait", "duration_s": 1.0})
    put(api, "tech", plan)
    diff = api.get("tech", "/plans/mine/diff", params={"from": 1, "to": 2}).json()
    assert (diff["from_version"], diff["to_version"]) == (1, 2)
    changed, added = diff["changes"]
    assert (changed["change"], changed["old_index"], changed["new_index"]) == ("changed", 1, 1)
    assert changed["fields"] == [{"field": "pressure_mpa", "old": 2.0, "new": 3.0}]
    assert (added["change"], added["new_index"], added["kind"]) == ("added", 3, "wait")
    same = api.get("tech", "/plans/mine/diff", params={"from": 2, "to": 2}).json()
    assert same["changes"] == []
    missing = api.get("tech", "/plans/mine/diff", params={"from": 1, "to": 9})
    assert missing.status_code == 404
    assert api.get("tech", "/plans/mine/diff", params={"from": 0, "to": 1}).status_code == 422


def test_a_run_of_a_stored_plan_records_the_version_it_runs(api: Api):
    put(api, "tech", body())
    put(api, "tech", body(pressure_mpa=3.0))
    run = api.post("tech", "/runs", json={"plan": "mine"}).json()
    assert run["plan_name"] == "mine" and run["settings"]["plan_version"] == 2
    assert run["plan"]["steps"][1]["pressure_mpa"] == 3.0
    inline = api.post("tech", "/runs", json={"plan": body()}).json()
    assert inline["settings"]["plan_version"] is None
