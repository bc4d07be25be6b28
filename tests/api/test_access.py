"""Who may do what, and what bad input gets: against the real server."""

from __future__ import annotations

import httpx
import pytest

from tests.api.helpers import FIRST_STOP, create
from trackbench.analysis.stop_result import ACCEPTANCE_LIMIT, CHANNELS, TABLE3, VERDICT_CHANNELS
from trackbench.contracts.channels import CHANNELS as RECORDED

pytestmark = pytest.mark.system

API = "/api/v1"


def test_no_credentials_is_401_on_every_operation_but_health(service):
    with service.client(None) as anonymous:
        assert anonymous.get(f"{API}/health").status_code == 200
        for method, path in (
            ("GET", "/runs"),
            ("POST", "/runs"),
            ("GET", "/benches"),
            ("POST", "/benches/1/estop"),
            ("POST", "/benches/1/estop/reset"),
            ("POST", "/runs/1/estop"),
            ("GET", "/users"),
        ):
            r = anonymous.request(method, f"{API}{path}", json={})
            assert r.status_code == 401, (method, path, r.text)
            assert r.headers["www-authenticate"] == "Bearer"
        bogus = anonymous.get(f"{API}/runs", headers={"Authorization": "Bearer not-a-token"})
        assert bogus.status_code == 401


def test_a_manager_reads_but_cannot_launch_or_abort(service):
    with service.client("tech") as tech:
        run_id = create(tech, **FIRST_STOP)
    with service.client("boss") as boss:
        assert boss.get(f"{API}/runs").status_code == 200
        assert boss.get(f"{API}/runs/{run_id}").status_code == 200
        for path in (
            "/runs",
            f"/runs/{run_id}/launch",
            f"/runs/{run_id}/abort",
            f"/runs/{run_id}/dry-run",
        ):
            r = boss.post(f"{API}{path}", json=FIRST_STOP)
            assert r.status_code == 403 and "manager" in r.json()["detail"], path
        assert boss.delete(f"{API}/runs/{run_id}").status_code == 403
        assert boss.get(f"{API}/users").status_code == 403
        # e-stop is never blocked by anything but authentication
        assert boss.post(f"{API}/runs/{run_id}/estop").status_code == 200


def test_a_technician_cannot_manage_users_or_limits(service):
    with service.client("tech") as tech:
        assert tech.post(f"{API}/users", json={}).status_code == 403
        r = tech.put(f"{API}/benches/1/limits", json={"limits": {"overspeed": {"warning": 1}}})
        assert r.status_code == 403


def test_the_browser_login_sets_an_httponly_samesite_cookie_that_authenticates(service):
    r = httpx.post(
        f"{service.url}{API}/auth/login",
        json={"username": "boss", "password": "manager-password1"},
    )
    assert r.status_code == 200 and r.json()["token_type"] == "bearer"
    cookie = r.headers["set-cookie"].lower()
    assert "httponly" in cookie and "samesite=strict" in cookie
    # a browser sends its page's Origin with every POST (api/security.py, issue 15)
    origin = {"Origin": service.url}
    with httpx.Client(base_url=service.url, cookies=r.cookies, headers=origin) as browser:
        assert browser.get(f"{API}/auth/me").json()["role"] == "manager"
        assert browser.post(f"{API}/auth/logout").status_code == 204
    with httpx.Client(base_url=service.url, cookies=r.cookies) as browser:
        assert browser.get(f"{API}/auth/me").status_code == 401


def test_wrong_passwords_are_401_and_audited(service):
    r = httpx.post(f"{service.url}{API}/auth/login", json={"username": "boss", "password": "x"})
    assert r.status_code == 401
    with service.client("admin") as admin:
        entries = admin.get(f"{API}/audit").json()
    assert any(e["action"] == "login_failed" and e["actor"] == "boss" for e in entries)


def test_api_tokens_carry_their_own_role_and_can_be_revoked(service):
    with service.client("admin") as admin:
        made = admin.post(f"{API}/tokens", json={"name": "ci-reader", "role": "manager"}).json()
        assert made["token"] and made["role"] == "manager"
        listed = admin.get(f"{API}/tokens").json()
        assert all(t["token"] is None for t in listed)  # the secret is shown once
        with httpx.Client(base_url=service.url) as robot:
            robot.headers["Authorization"] = f"Bearer {made['token']}"
            assert robot.get(f"{API}/runs").status_code == 200
            assert robot.post(f"{API}/runs", json=FIRST_STOP).status_code == 403
            assert admin.delete(f"{API}/tokens/{made['id']}").status_code == 204
            assert robot.get(f"{API}/runs").status_code == 401


@pytest.mark.parametrize(
    ("body", "location"),
    [
        ({"plan": "no-such-plan"}, ["body", "plan"]),
        ({"period_s": 0.5}, ["body", "period_s"]),
        ({"variant": "e"}, ["body", "variant"]),
        ({"stops": [10]}, ["body", "stops"]),
        ({"vehicle_id": 999}, ["body", "vehicle_id"]),
        ({"surprise": 1}, ["body", "surprise"]),
        (
            {
                "plan": {
                    "name": "x",
                    "steps": [{"kind": "spin_up"}, {"kind": "brake", "pressure_mpa": 99}],
                }
            },
            ["body", "plan", "steps[1]", "pressure_mpa"],
        ),
        (
            {"plan": {"name": "x", "steps": [{"kind": "brake", "road": {"phi": [0.9, 0.2]}}]}},
            ["body", "plan", "steps[0]", "road", "phi"],
        ),
        (
            {"blending": {"retarder_only_above_rpm": 400}},
            ["body", "blending", "mechanical_only_below_rpm"],
        ),
        (
            {"blending": {"mechanical_only_below_rpm": -1}},
            ["body", "blending", "mechanical_only_below_rpm"],
        ),
        (
            {"blending": {"retarder_only_above_rpm": None}},
            ["body", "blending", "retarder_only_above_rpm"],
        ),
    ],
)
def test_bad_run_input_is_a_422_naming_the_field(service, body, location):
    with service.client("tech") as tech:
        before = tech.get(f"{API}/runs").json()["total"]
        r = tech.post(f"{API}/runs", json=body)
        assert r.status_code == 422, r.text
        problem = r.json()
        assert problem["detail"][0]["loc"] == location
        assert problem["message"].startswith(".".join(location))
        assert tech.get(f"{API}/runs").json()["total"] == before  # nothing half-written


def test_bad_vehicle_limits_and_unknowns(service):
    with service.client("admin") as admin:
        r = admin.post(f"{API}/vehicles", json={"name": "heavy", "parameters": {"mass_kg": -1}})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == [
            "body",
            "parameters",
            "mass_kg",
        ]
        r = admin.put(f"{API}/benches/1/limits", json={"limits": {"overspeed": {"warning": 5000}}})
        assert r.status_code == 422 and "overspeed" in r.json()["message"]
        assert admin.get(f"{API}/runs/424242").status_code == 404
        assert admin.get(f"{API}/benches/9").status_code == 404
        r = admin.get(f"{API}/runs/1/data", params={"channels": "nope"})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "channels"]


def test_vehicle_versions_are_kept_and_limits_changes_audited(service):
    with service.client("admin") as admin:
        first = admin.post(
            f"{API}/vehicles", json={"name": "light", "parameters": {"mass_kg": 20000}}
        )
        second = admin.post(
            f"{API}/vehicles", json={"name": "light", "parameters": {"mass_kg": 22000}}
        )
        assert (first.json()["version"], second.json()["version"]) == (1, 2)
        versions = admin.get(f"{API}/vehicles", params={"name": "light"}).json()
        assert [v["parameters"]["mass_kg"] for v in versions] == [22000, 20000]
        run = admin.post(
            f"{API}/runs", json={**FIRST_STOP, "vehicle_id": first.json()["id"]}
        ).json()
        assert run["vehicle_id"] == first.json()["id"]
        r = admin.put(f"{API}/benches/1/limits", json={"limits": {"overspeed": {"warning": 1750}}})
        assert r.status_code == 200
        assert next(x for x in r.json() if x["name"] == "overspeed")["warning"] == 1750
        assert any(e["action"] == "limits_changed" for e in admin.get(f"{API}/audit").json())


def test_model_evaluate_has_the_cli_contract(service):
    with service.client("boss") as boss:
        ok = boss.post(
            f"{API}/model/evaluate",
            json={"road": {"beta_deg": 10}, "brake_force_n": [80000, 80000], "speed_mps": 10},
        )
        assert ok.status_code == 200 and "transfer_torque_nm" in ok.text
        bad = boss.post(f"{API}/model/evaluate", json={"brake_force_n": [1, -1], "speed_mps": 1})
        assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == [
            "body",
            "brake_force_n[1]",
        ]


def test_the_constants_are_the_servers_own(service):
    """The dashboard draws and checks with these: each is the figure of the module that owns it."""
    with service.client("boss") as boss:
        c = boss.get(f"{API}/constants").json()
    assert c["acceptance_limit"] == ACCEPTANCE_LIMIT and c["table3"] == TABLE3
    assert c["error_channels"] == list(CHANNELS) and c["verdict_channels"] == list(VERDICT_CHANNELS)
    assert c["blending"] == {"retarder_only_above_rpm": 1000.0, "mechanical_only_below_rpm": 500.0}
    assert c["step_ranges"]["pressure_mpa"] == [0.0, 10.0]
    assert list(c["channels"]) == list(RECORDED) and c["channels"]["brake_torque_nm_left"] == "N·m"
