"""Logins under attack, against the real server (issue 15): back-off with 429 and Retry-After,
the same argon2 work for unknown users, bounded audit rows, 200 parallel logins beside a run."""

from __future__ import annotations

import concurrent.futures
import statistics
import time
from collections.abc import Iterator

import httpx
import pytest

from tests.api.helpers import FIRST_STOP, launch, wait_end
from tests.server import PASSWORDS, Service, rss_mb, running_service
from trackbench.service.logins import FREE_FAILURES_USER

pytestmark = pytest.mark.system

API = "/api/v1"
# the back-off's cap for this module's service: the 200 parallel logins' wait is waited out, and
# at the default 300 s it took 47–340 s of CI (how many hashes end inside the wait varies)
MAX_WAIT_S = 8


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    env = {"TRACKBENCH_LOGIN_MAX_WAIT_S": str(MAX_WAIT_S)}
    with running_service(tmp_path_factory.mktemp("service"), env=env) as running:
        yield running


def attempt(service, user: str, password: str) -> httpx.Response:
    return httpx.post(
        f"{service.url}{API}/auth/login",
        json={"username": user, "password": password},
        timeout=60.0,
    )


def wait_out(response: httpx.Response) -> None:
    time.sleep(float(response.headers["Retry-After"]))


def test_wrong_passwords_back_off_and_even_the_right_one_waits(service):
    failures = [attempt(service, "boss", "wrong") for _ in range(FREE_FAILURES_USER + 1)]
    assert [f.status_code for f in failures] == [401] * (FREE_FAILURES_USER + 1)
    # the failure that starts the wait says so; the free ones do not
    assert [f.headers.get("Retry-After") for f in failures] == [None] * FREE_FAILURES_USER + ["1"]
    refused = attempt(service, "boss", PASSWORDS["boss"])
    assert refused.status_code == 429
    assert refused.headers["Retry-After"] == "1" and "failed logins" in refused.json()["detail"]
    wait_out(refused)
    assert attempt(service, "boss", PASSWORDS["boss"]).status_code == 200  # and clears it
    assert attempt(service, "boss", "wrong").status_code == 401
    with service.client("admin") as admin:
        rows = [
            e
            for e in admin.get(f"{API}/audit").json()
            if e["action"] == "login_failed" and e["target"] == "user:boss"
        ]
    # 5 failures: audited at the 1st, 2nd and 4th of the first series, the 1st after the success
    assert [r["detail"]["failures"] for r in reversed(rows)] == [1, 2, 4, 1]


@pytest.mark.realtime
def test_an_unknown_user_costs_the_same_argon2_work_as_a_known_one(service):
    def seconds(user: str) -> float:
        started = time.perf_counter()
        assert attempt(service, user, "wrong").status_code == 401
        return time.perf_counter() - started

    known = statistics.median(seconds("tech") for _ in range(3))
    attempt(service, "tech", PASSWORDS["tech"])  # clear its count
    unknown = statistics.median(seconds(f"nobody{i}") for i in range(3))
    # argon2id is ≈ 50 ms against a lookup's ≈ 1 ms: without the dummy hash the ratio is ≈ 0.05
    assert 0.3 < unknown / known < 3.0, (known, unknown)
    assert attempt(service, "tech", PASSWORDS["tech"]).status_code == 200


def test_200_parallel_logins_beside_a_run_get_429s_and_change_nothing_of_the_run(service):
    """The attacked run completes with the very samples of a quiet run of the same plan and seed
    (lockstep: the bench's numbers cannot depend on the load). Its wall-clock figures under the
    attack are `make bench`'s (benchmarks/service.py), not a timed test."""
    assert service.proc is not None
    before = rss_mb(service.proc.pid)
    with service.client("tech") as tech:
        run_id = launch(tech)
        with concurrent.futures.ThreadPoolExecutor(max_workers=50) as pool:
            answers = list(pool.map(lambda _: attempt(service, "admin", "wrong"), range(200)))
        grown_mb = rss_mb(service.proc.pid) - before
        codes = [a.status_code for a in answers]
        run = wait_end(tech, run_id)
        quiet = wait_end(tech, launch(tech, **FIRST_STOP, pace="max"))  # lockstep: pace-free
        attacked, alone = (tech.get(f"{API}/runs/{r['id']}/report").json() for r in (run, quiet))
    assert set(codes) <= {401, 429} and codes.count(429) > 150, codes
    assert all("Retry-After" in a.headers for a in answers if a.status_code == 429)
    assert run["status"] == quiet["status"] == "completed" and run["verdict"] != "fail", run
    assert attacked["run"]["bench_sha256"] == alone["run"]["bench_sha256"]
    assert attacked["summary"]["loop"]["periods"] == alone["summary"]["loop"]["periods"]
    assert grown_mb < 300, grown_mb  # 40 argon2 hashes at once held ≈ 2.5 GiB
    # the longest wait any answer gave: hashes still running when the first 429s went out end
    # later as 401s that lengthen the wait, and say so; never beyond the service's cap
    longest = max(answers, key=lambda a: float(a.headers.get("Retry-After", 0)))
    assert 1 <= float(longest.headers["Retry-After"]) <= MAX_WAIT_S, longest.headers
    wait_out(longest)
    assert attempt(service, "admin", PASSWORDS["admin"]).status_code == 200
