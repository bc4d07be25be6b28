"""A lab of benches on one service (issue 17): `trackbench serve --benches N` starts N embedded
twins, one bench each. Runs on different benches proceed at the same time; a bench's e-stop
latches that bench only, and only its own reset clears it; lists filter by bench."""

from __future__ import annotations

import pytest

from tests.api.helpers import create, launch, wait_end, wait_until
from tests.api.test_estop import RESET
from tests.plans import short_body
from tests.server import running_service

pytestmark = pytest.mark.system

API = "/api/v1"
SHORT = {"plan": short_body(0.5)}


@pytest.fixture(scope="module")
def lab(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    with running_service(tmp_path_factory.mktemp("lab"), env={"TRACKBENCH_BENCHES": "2"}) as lab:
        yield lab


def _connected(client, bench_id: int) -> bool:  # type: ignore[no-untyped-def]
    return bool(client.get(f"{API}/benches/{bench_id}").json()["status"]["connected"])


def test_each_bench_has_its_own_twin_and_runs_on_both_proceed_at_once(lab):
    with lab.client("tech") as tech:
        benches = tech.get(f"{API}/benches").json()
        assert [b["name"] for b in benches] == ["bench-1", "bench-2"]
        assert len({b["bus"] for b in benches}) == 2  # two twins, two hubs
        ids = [b["id"] for b in benches]
        runs = [launch(tech, bench_id=bench_id, **SHORT) for bench_id in ids]
        # both benches hold a run at the same moment
        wait_until(
            tech,
            runs[1],
            lambda _: all(
                tech.get(f"{API}/benches/{b}").json()["status"]["current_run_id"] == r
                for b, r in zip(ids, runs, strict=True)
            ),
            timeout_s=60,
        )
        ended = [wait_end(tech, run_id) for run_id in runs]
        assert [r["status"] for r in ended] == ["completed", "completed"], ended
        assert [r["bench_id"] for r in ended] == ids
        for bench_id, run_id in zip(ids, runs, strict=True):
            listed = tech.get(f"{API}/runs", params={"bench_id": bench_id}).json()["items"]
            assert run_id in [r["id"] for r in listed]
            assert {r["bench_id"] for r in listed} == {bench_id}


def test_a_bench_estop_latches_that_bench_only(lab):
    with lab.client("tech") as tech:
        one, two = (b["id"] for b in tech.get(f"{API}/benches").json())
        run_on_one = launch(tech, bench_id=one, **SHORT)
        order = tech.post(f"{API}/benches/{two}/estop")
        assert order.status_code == 200 and order.json()["status"] == "estop", order.text
        assert tech.get(f"{API}/benches/{two}").json()["status"]["estop"]["latched"]
        assert tech.get(f"{API}/benches/{one}").json()["status"]["estop"] == {"latched": False}
        refused = tech.post(f"{API}/runs/{create(tech, bench_id=two, **SHORT)}/launch")
        assert refused.status_code == 409 and "latched" in refused.text
        assert wait_end(tech, run_on_one)["status"] == "completed"  # the other bench went on
        reset = tech.post(f"{API}/benches/{two}/estop/reset", json=RESET)
        assert reset.status_code == 200, reset.text
        wait_until(tech, run_on_one, lambda _: _connected(tech, two), timeout_s=30)
        after = launch(tech, bench_id=two, **SHORT)
        assert wait_end(tech, after)["status"] == "completed"
