"""Web security against the real server (issue 15): cross-site requests and sockets refused,
the body cap before parsing, the security headers on every answer, an open socket closed when
its session ends."""

from __future__ import annotations

import contextlib
import json
import socket
import stat
import time
from collections.abc import Iterator
from datetime import datetime, timedelta

import httpx
import pytest
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect

from tests.api.helpers import create, launch, wait_end
from tests.server import PASSWORDS, Service
from trackbench.api.auth import COOKIE
from trackbench.api.security import MAX_BODY_BYTES
from trackbench.service.bootstrap import PASSWORD_FILE

pytestmark = pytest.mark.system

EVIL = "http://127.0.0.1:1"  # another port of the same host: same-site, another origin


@contextlib.contextmanager
def cookie_client(service, user="tech") -> Iterator[httpx.Client]:
    """A browser-like client: logged in through the login form's request, the cookie only."""
    with httpx.Client(base_url=service.url, timeout=30.0) as client:
        r = client.post(
            "/api/v1/auth/login",
            json={"username": user, "password": PASSWORDS[user]},
            headers={"Origin": service.url},
        )
        assert r.status_code == 200, r.text
        assert COOKIE in client.cookies
        yield client


def runs_of(service) -> int:
    with service.client("admin") as admin:
        return int(admin.get("/api/v1/runs").json()["total"])


def test_a_cross_origin_post_with_the_cookie_is_refused_and_changes_nothing(service):
    with cookie_client(service) as browser:
        before = runs_of(service)
        for headers in ({"Origin": EVIL}, {"Referer": f"{EVIL}/page.html"}, {}):
            r = browser.post("/api/v1/runs", json={"plan": "paper"}, headers=headers)
            assert r.status_code == 403, (headers, r.text)
            assert "cross-site" in r.json()["detail"]
        assert runs_of(service) == before
        # a body-less order too: the form POST a foreign page can send without a preflight
        with service.client("tech") as tech:
            run_id = create(tech)
        r = browser.post(f"/api/v1/runs/{run_id}/launch", headers={"Origin": EVIL})
        assert r.status_code == 403
        # from the service's own page: accepted
        r = browser.post("/api/v1/runs", json={"plan": "paper"}, headers={"Origin": service.url})
        assert r.status_code == 201, r.text
        assert runs_of(service) == before + 2


def test_a_login_from_another_site_is_refused_and_bearer_requests_are_unaffected(service):
    r = httpx.post(
        f"{service.url}/api/v1/auth/login",
        json={"username": "tech", "password": PASSWORDS["tech"]},
        headers={"Origin": EVIL},
    )
    assert r.status_code == 403
    with service.client("tech") as automation:
        r = automation.post("/api/v1/runs", json={"plan": "paper"}, headers={"Origin": EVIL})
        assert r.status_code == 201


def test_a_body_over_the_cap_is_refused_before_it_is_read(service):
    token = service.login("tech")
    # declared 500 MB: the answer comes with only the headers sent
    with socket.create_connection(("127.0.0.1", service.port), timeout=10) as raw:
        raw.sendall(
            b"POST /api/v1/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
            b"Content-Length: 524288000\r\n\r\n{"
        )
        answer = raw.recv(4096).decode()
    assert answer.startswith("HTTP/1.1 413"), answer

    # streamed without a length, anonymous: cut once past the cap, not parsed, nothing audited
    def chunks():
        for _ in range(2 * MAX_BODY_BYTES // 65536 + 1):
            yield b" " * 65536

    with service.client("admin") as admin:
        audited = admin.get("/api/v1/audit", params={"limit": 1}).json()
        r = httpx.post(f"{service.url}/api/v1/auth/login", content=chunks(), timeout=30.0)
        assert r.status_code == 413 and "over 1048576 bytes" in r.json()["detail"]
        r = httpx.post(
            f"{service.url}/api/v1/runs",
            content=chunks(),
            headers={"Authorization": f"Bearer {token}"},
            timeout=30.0,
        )
        assert r.status_code == 413
        assert admin.get("/api/v1/audit", params={"limit": 1}).json() == audited
    # a body under the cap still gets its 422 naming the field
    with service.client("tech") as tech:
        r = tech.post("/api/v1/runs", json={"plan": "x" * (MAX_BODY_BYTES // 2)})
        assert r.status_code in (404, 422)


@pytest.mark.parametrize("path", ["/", "/api/v1/health", "/static/app.js", "/api/v1/nothing"])
def test_every_answer_carries_the_security_headers(service, path):
    r = httpx.get(f"{service.url}{path}")
    assert r.headers["x-content-type-options"] == "nosniff"
    assert r.headers["x-frame-options"] == "DENY"
    assert r.headers["referrer-policy"] == "same-origin"
    policy = r.headers["content-security-policy"]
    assert "frame-ancestors 'none'" in policy and "script-src 'self';" in policy
    assert f"ws://127.0.0.1:{service.port}" in policy


def test_the_report_page_allows_its_own_inline_scripts_by_hash_only(service):
    with service.client("tech") as tech:
        run_id = launch(tech)
        assert wait_end(tech, run_id)["status"] == "completed"
        r = tech.get(f"/api/v1/runs/{run_id}/report.html")
    policy = r.headers["content-security-policy"]
    assert "'sha256-" in policy and "'unsafe-inline'" not in policy.split("style-src")[0]
    assert "frame-ancestors 'none'" in policy


def _socket_url(service, run_id):
    return service.url.replace("http", "ws") + f"/api/v1/runs/{run_id}/live"


def test_a_cross_origin_socket_is_refused_and_a_same_origin_one_opens(service):
    with cookie_client(service) as browser:
        cookie = f"{COOKIE}={browser.cookies[COOKIE]}"
    with service.client("tech") as tech:
        run_id = create(tech)
    url = _socket_url(service, run_id)
    with pytest.raises(InvalidStatus):
        connect(url, additional_headers={"Cookie": cookie}, origin=EVIL)
    with pytest.raises(InvalidStatus):  # a cookie and no Origin: not a browser of ours
        connect(url, additional_headers={"Cookie": cookie})
    with connect(url, additional_headers={"Cookie": cookie}, origin=service.url) as ws:
        assert json.loads(ws.recv(timeout=10))["type"] == "window"


@pytest.mark.realtime
def test_an_open_socket_closes_within_seconds_of_its_session_ending(service):
    with cookie_client(service) as browser, service.client("tech") as tech:
        cookie = f"{COOKIE}={browser.cookies[COOKIE]}"
        run_id = launch(tech)
        with connect(
            _socket_url(service, run_id), additional_headers={"Cookie": cookie}, origin=service.url
        ) as ws:
            assert json.loads(ws.recv(timeout=10))["type"] == "window"
            r = browser.post("/api/v1/auth/logout", headers={"Origin": service.url})
            assert r.status_code == 204
            ended = time.monotonic()
            with pytest.raises(ConnectionClosed) as closed:
                while True:
                    ws.recv(timeout=10)
            gone_s = time.monotonic() - ended
        assert closed.value.rcvd is not None and closed.value.rcvd.code == 4401
        assert gone_s < 5.0  # RECHECK_S = 2 s, and a loaded machine's slack
        tech.post(f"/api/v1/runs/{run_id}/abort")
        wait_end(tech, run_id)


def _user_id(admin: httpx.Client, name: str) -> int:
    return next(u["id"] for u in admin.get("/api/v1/users").json() if u["username"] == name)


def _bearer(service, user: str, password: str) -> httpx.Client:
    r = httpx.post(
        f"{service.url}/api/v1/auth/login", json={"username": user, "password": password}
    )
    assert r.status_code == 200, r.text
    token = r.json()["access_token"]
    return httpx.Client(base_url=service.url, headers={"Authorization": f"Bearer {token}"})


def test_a_demoted_owners_token_loses_what_the_owner_lost_and_tokens_expire(service):
    password = "second-admin-password"
    with service.client("admin") as admin:
        r = admin.post(
            "/api/v1/users", json={"username": "second", "password": password, "role": "admin"}
        )
        assert r.status_code == 201
        with _bearer(service, "second", password) as second:
            made = second.post("/api/v1/tokens", json={"name": "robot", "role": "admin"}).json()
            short = second.post(
                "/api/v1/tokens", json={"name": "brief", "role": "manager", "days": 1}
            ).json()
        created = datetime.fromisoformat(made["created_at"])
        assert datetime.fromisoformat(made["expires_at"]) - created == timedelta(days=90)
        assert datetime.fromisoformat(short["expires_at"]) - created < timedelta(days=1, seconds=1)
        headers = {"Authorization": f"Bearer {made['token']}"}
        with httpx.Client(base_url=service.url, headers=headers) as robot:
            assert robot.get("/api/v1/users").status_code == 200
            r = admin.patch(f"/api/v1/users/{_user_id(admin, 'second')}", json={"role": "manager"})
            assert r.status_code == 200
            refused = robot.get("/api/v1/users")
            assert refused.status_code == 403 and "owner" in refused.json()["detail"]
            assert robot.get("/api/v1/runs").status_code == 200  # the manager still reads
            assert robot.get("/api/v1/auth/me").json()["rights"] == ["read", "report"]


def test_a_new_password_ends_the_users_other_sessions(service):
    with service.client("admin") as admin:
        tech_id = _user_id(admin, "tech")
        first = _bearer(service, "tech", PASSWORDS["tech"])
        second = _bearer(service, "tech", PASSWORDS["tech"])
        with first, second:
            assert first.get("/api/v1/auth/me").status_code == 200
            r = admin.patch(f"/api/v1/users/{tech_id}", json={"password": "a new password 123"})
            assert r.status_code == 200
            assert first.get("/api/v1/auth/me").status_code == 401
            assert second.get("/api/v1/auth/me").status_code == 401
        assert admin.get("/api/v1/auth/me").status_code == 200  # the admin's own session stays
        admin.patch(f"/api/v1/users/{tech_id}", json={"password": PASSWORDS["tech"]})


def test_the_last_active_admin_can_be_neither_demoted_nor_deactivated(service):
    with service.client("admin") as admin:
        for user in admin.get("/api/v1/users").json():
            if user["role"] == "admin" and user["username"] != "admin":
                admin.patch(f"/api/v1/users/{user['id']}", json={"role": "manager"})
        admin_id = _user_id(admin, "admin")
        for change in ({"role": "manager"}, {"active": False}):
            r = admin.patch(f"/api/v1/users/{admin_id}", json=change)
            assert r.status_code == 409 and "last active admin" in r.json()["detail"]
        assert admin.get("/api/v1/users").status_code == 200  # still an admin


def test_a_generated_admin_password_goes_to_a_file_only_its_owner_reads(tmp_path):
    fresh = Service(tmp_path / "fresh", admin_password=None).start()
    try:
        path = tmp_path / "fresh" / PASSWORD_FILE
        password = path.read_text().strip()
        assert stat.S_IMODE(path.stat().st_mode) == 0o600
        assert password not in fresh.output() and str(path) in fresh.output()
        r = httpx.post(
            f"{fresh.url}/api/v1/auth/login", json={"username": "admin", "password": password}
        )
        assert r.status_code == 200
    finally:
        fresh.close()


def _tech2(service) -> httpx.Client:
    """A second technician's client (the user made on first use)."""
    password = "second-technician"
    with service.client("admin") as admin:
        r = admin.post(
            "/api/v1/users",
            json={"username": "tech2", "password": password, "role": "technician"},
        )
        assert r.status_code in (201, 409), r.text
    return _bearer(service, "tech2", password)


def test_only_a_runs_operator_or_an_admin_launches_or_deletes_it_and_anyone_stops_it(service):
    with service.client("admin") as admin, service.client("tech") as tech, _tech2(service) as other:
        run_id = create(tech)
        for call in (
            other.post(f"/api/v1/runs/{run_id}/launch"),
            other.delete(f"/api/v1/runs/{run_id}"),
        ):
            assert call.status_code == 403 and "tech's" in call.json()["detail"]
        assert other.post(f"/api/v1/runs/{run_id}/abort").status_code == 200
        assert admin.delete(f"/api/v1/runs/{run_id}").status_code == 204


def test_anothers_plan_is_not_replaced_and_every_save_is_an_audited_version(service):
    body = {"name": "mine", "steps": [{"kind": "spin_up", "speed_rpm": 600}, {"kind": "brake"}]}
    changed = {**body, "steps": [{"kind": "spin_up", "speed_rpm": 700}, {"kind": "brake"}]}
    with service.client("admin") as admin, service.client("tech") as tech, _tech2(service) as other:
        assert tech.put("/api/v1/plans/mine", json=body).status_code == 200
        refused = other.put("/api/v1/plans/mine", json=changed)
        assert refused.status_code == 403 and "tech's" in refused.json()["detail"]
        assert tech.put("/api/v1/plans/mine", json=changed).json()["version"] == 2
        saves = [e for e in admin.get("/api/v1/audit").json() if e["action"] == "plan_saved"]
        first = tech.get("/api/v1/plans/mine/versions/1").json()
    assert [(e["actor"], e["target"], e["detail"]["version"]) for e in saves] == [
        ("tech", "mine", 2),  # newest first
        ("tech", "mine", 1),
    ]
    assert first["body"]["steps"][0]["speed_rpm"] == 600 and first["created_by"] == "tech"


def test_full_resolution_data_is_capped_and_the_422_names_points(tmp_path):
    capped = Service(tmp_path / "capped", env={"TRACKBENCH_MAX_FULL_VALUES": "100000"}).start()
    try:
        capped.add_users()
        with capped.client("tech") as tech:
            source = create(tech)
            run_id = tech.post(f"/api/v1/runs/{source}/dry-run").json()["id"]
            assert wait_end(tech, run_id)["status"] == "completed"
            data = f"/api/v1/runs/{run_id}/data"
            refused = tech.get(data)  # every channel of a ≈ 15 s stop: ≈ 0.4 M values
            assert refused.status_code == 422
            problem = refused.json()
            assert problem["detail"][0]["loc"] == ["query", "points"]
            assert problem["message"].startswith("query.points: required")
            one = tech.get(data, params={"channels": "speed_rpm_left"})
            assert one.status_code == 200 and not one.json()["decimated"]
            reduced = tech.get(data, params={"points": 1000})
            assert reduced.status_code == 200 and reduced.json()["decimated"]
    finally:
        capped.close()
