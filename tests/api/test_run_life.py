"""The whole life of a run on the twin through the real server and database file: create,
launch, live frames, report, exports (CSV and MDF4 read back); a busy bench; e-stop; dry run."""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest
from websockets.sync.client import connect

from tests.api.helpers import FIRST_STOP, create, launch, wait_end, wait_until
from trackbench.analysis.export import read_mdf4_metadata
from trackbench.analysis.record import raw_sha256
from trackbench.bench.truth import TwinTruth
from trackbench.contracts.channels import CHANNELS, COLUMN

pytestmark = pytest.mark.system


def _live(service, token, run_id, frames_wanted=None):
    """Messages of the run's live stream until its end (or `frames_wanted` frames)."""
    url = service.url.replace("http", "ws") + f"/api/v1/runs/{run_id}/live"
    messages = []
    with connect(url, additional_headers={"Authorization": f"Bearer {token}"}) as ws:
        while True:
            message = json.loads(ws.recv(timeout=30))
            messages.append(message)
            frames = sum(1 for m in messages if m["type"] == "frame")
            if message["type"] == "end" or (frames_wanted and frames >= frames_wanted):
                return messages


@pytest.fixture(scope="module")
def finished(service):
    """One paper first stop run to its end while a live client watches it."""
    token = service.login("tech")
    with service.client("tech") as tech:
        run_id = launch(tech)
        messages = _live(service, token, run_id)
        run = wait_end(tech, run_id)
    return run_id, run, messages


def test_a_run_streams_live_frames_with_progress_and_error(finished):
    _, _, messages = finished
    assert messages[0]["type"] == "window" and messages[-1]["type"] == "end"
    frames = [m for m in messages if m["type"] == "frame"]
    assert len(frames) > 100  # 20 Hz over ≈ 14 s
    assert set(frames[-1]["channels"]) >= {
        "brake_torque_nm_left",
        "brake_torque_nm_right",
        "chamber_torque_nm",
        "transfer_torque_nm",
        "radius_m",
        "speed_rpm_left",
        "target_rpm_left",
    }
    assert all(len(f["t_s"]) == len(f["channels"]["speed_rpm_left"]) for f in frames)
    times = [t for f in frames for t in f["t_s"]]
    assert times == sorted(times)
    steps = {f["progress"]["step"] for f in frames}
    assert steps == {1, 2, 3}, [f["progress"] for f in frames[-3:]]
    assert frames[0]["progress"]["steps"] == 3
    braking = [f for f in frames if f["e"]]
    assert braking, "the current stop's E appears while it brakes"
    assert 0.0 <= braking[-1]["e"]["speed"] < 0.05
    assert messages[-1]["status"] == "completed"


def test_the_finished_run_has_its_table3_row_and_its_samples(finished, service):
    run_id, run, _ = finished
    assert run["status"] == "completed" and run["verdict"] == "pass"
    with service.client("boss") as manager:
        detail = manager.get(f"/api/v1/runs/{run_id}").json()
        (stop,) = detail["results"]
        assert stop["road"] == "horizontal" and stop["pressure_mpa"] == 1.0
        assert stop["e_max"]["speed"] < 0.05 and stop["table3"]["speed"] == 0.009
        assert detail["samples"] > 10_000  # ≈ 14 s at 1 kHz
        assert detail["summary"]["loop"]["period_p99_us"] > 0
        events = manager.get(f"/api/v1/runs/{run_id}/events").json()
        assert [e["cause"] for e in events if e["kind"] == "safe_state"] == ["end"]
        report = manager.get(f"/api/v1/runs/{run_id}/report").json()
        assert json.dumps(report, allow_nan=False)
        html = manager.get(f"/api/v1/runs/{run_id}/report.html").text
        assert "horizontal" in html and "/static/plotly.min.js" in html
        download = manager.get(f"/api/v1/runs/{run_id}/report.html", params={"download": True})
        assert "attachment" in download.headers["content-disposition"]
        assert "https://" not in download.text.split("<script", 1)[0]


def _full_data(client, run_id):
    body = client.get(f"/api/v1/runs/{run_id}/data").json()
    assert body["decimated"] is False
    columns = [body["t_s"], *(body["channels"][name] for name in CHANNELS[1:])]
    return np.array([[math.nan if v is None else v for v in col] for col in columns]).T


def test_exports_carry_the_run_and_the_hash_of_its_raw_data(finished, service, tmp_path):
    run_id, run, _ = finished
    with service.client("boss") as manager:
        text = manager.get(f"/api/v1/runs/{run_id}/export.csv").text
        mdf = manager.get(f"/api/v1/runs/{run_id}/export.mf4")
        json_data = _full_data(manager, run_id)
    lines = text.splitlines()
    comments = dict(line[2:].split(": ", 1) for line in lines if line.startswith("# "))
    body = [line for line in lines if not line.startswith("#")]
    assert tuple(body[0].split(",")) == CHANNELS
    data = np.loadtxt(io.StringIO("\n".join(body[1:])), delimiter=",", ndmin=2)
    assert data.shape == (run["samples"], len(CHANNELS))
    assert comments["run_id"] == str(run_id) and comments["raw_sha256"] == raw_sha256(data)
    # the JSON data endpoint has the same samples (JSON has no inf or NaN: they are null)
    finite = np.isfinite(data)
    assert np.array_equal(json_data[finite], data[finite])
    assert np.isnan(json_data[~finite]).all()
    assert mdf.content[:8] == b"MDF     "
    path = tmp_path / "run.mf4"
    path.write_bytes(mdf.content)
    meta = read_mdf4_metadata(path)
    assert meta["run_id"] == run_id and meta["raw_sha256"] == comments["raw_sha256"]
    with service.client("boss") as manager:
        report = manager.get(f"/api/v1/runs/{run_id}/report").json()
    assert report["run"]["samples"] == run["samples"]
    assert report["run"]["raw_sha256"] == comments["raw_sha256"]
    assert meta["plan_name"] == run["plan_name"] and str(meta["vehicle_version"]) == "1"
    assert set(meta["channels"]) == set(CHANNELS)


def test_reduced_data_keeps_every_channels_extremes(finished, service):
    run_id, _, _ = finished
    with service.client("boss") as manager:
        full = _full_data(manager, run_id)
        body = manager.get(
            f"/api/v1/runs/{run_id}/data",
            params={"points": 2000, "channels": "brake_torque_nm_left,speed_rpm_left"},
        ).json()
    assert body["decimated"] and len(body["t_s"]) <= 2000
    for name in ("brake_torque_nm_left", "speed_rpm_left"):
        column = full[:, CHANNELS.index(name)]
        values = [v for v in body["channels"][name] if v is not None]
        assert max(values) == np.nanmax(column) and min(values) == np.nanmin(column)


def test_a_late_joiner_first_gets_the_recent_window(service):
    token = service.login("tech")
    with service.client("tech") as tech:
        run_id = launch(tech)
        wait_until(tech, run_id, lambda r: r["samples"] >= 3000)
        window = _live(service, token, run_id, frames_wanted=1)[0]
        tech.post(f"/api/v1/runs/{run_id}/abort")
        wait_end(tech, run_id)
    assert window["type"] == "window" and window["status"] == "running"
    assert window["t_s"][0] < 1.0 and window["t_s"][-1] >= 2.5
    assert window["progress"]["step"] >= 1
    assert len(window["e_history"]["t_s"]) > 50  # one E per frame (tests/api/test_live_merge.py)


def test_launching_on_a_busy_bench_is_a_409_and_estop_ends_the_run_safely(service):
    with service.client("tech") as tech:
        first = launch(tech)
        second = create(tech, **FIRST_STOP)
        busy = tech.post(f"/api/v1/runs/{second}/launch")
        assert busy.status_code == 409 and f"run {first}" in busy.json()["detail"]
        # the refused run never started: it may be deleted; a started one may not
        assert tech.delete(f"/api/v1/runs/{second}").status_code == 204
        assert tech.get(f"/api/v1/runs/{second}").status_code == 404
        assert tech.delete(f"/api/v1/runs/{second}").status_code == 404
        kept = tech.delete(f"/api/v1/runs/{first}")
        assert kept.status_code == 409 and "only a run never launched" in kept.json()["detail"]
        wait_until(tech, first, lambda r: (r["progress"] or {}).get("step_kind") == "brake")
        order = tech.post(f"/api/v1/runs/{first}/estop")
        assert order.status_code == 200 and order.json()["status"] == "stopping"
        run = wait_end(tech, first)
        assert run["status"] == "aborted"
        events = tech.get(f"/api/v1/runs/{first}/events").json()
        (safe,) = [e for e in events if e["kind"] == "safe_state"]
        assert safe["cause"] == "operator"
        end = next(e for e in events if e["kind"] == "end")
        assert end["detail"].startswith("spindles at rest")
        again = tech.post(f"/api/v1/runs/{first}/estop")  # never refused, even when over
        assert again.status_code == 200 and again.json()["status"] == "aborted"
        relaunch = tech.post(f"/api/v1/runs/{first}/launch")
        assert relaunch.status_code == 409
        reset = tech.post("/api/v1/benches/1/estop/reset", json={"reason": "test over"})
        assert reset.status_code == 200, reset.text
    with service.client("admin") as admin:
        actions = [a["action"] for a in admin.get("/api/v1/audit").json()]
        assert {"estop", "launch", "login", "delete"} <= set(actions)


def test_a_dry_run_predicts_the_stop_without_the_bench(service):
    with service.client("tech") as tech:
        source = create(tech, **FIRST_STOP)
        r = tech.post(f"/api/v1/runs/{source}/dry-run")
        assert r.status_code == 202 and r.json()["kind"] == "dry_run"
        run = wait_end(tech, r.json()["id"], timeout_s=60)
        assert run["status"] == "completed" and run["samples"] > 10_000
        detail = tech.get(f"/api/v1/runs/{run['id']}").json()
        assert detail["results"][0]["e_max"]["speed"] < 0.05
        assert detail["summary"]["loop"]["period_p99_us"] is None  # unpaced


def test_the_blending_thresholds_of_a_run_decide_where_the_brakes_switch(service):
    """A dry run with the mechanical brake from 1200 rpm and the retarder off below 700 rpm."""
    blending = {"retarder_only_above_rpm": 1200.0, "mechanical_only_below_rpm": 700.0}
    with service.client("tech") as tech:
        source = create(tech, **FIRST_STOP, blending=blending)
        assert tech.get(f"/api/v1/runs/{source}").json()["settings"]["blending"] == blending
        run = wait_end(tech, tech.post(f"/api/v1/runs/{source}/dry-run").json()["id"], 60)
        assert run["status"] == "completed"
        data = _full_data(tech, run["id"])
    braking = np.isfinite(data[:, COLUMN["target_rpm_left"]])  # the load simulation: the stop
    target, pressure, retarder = (
        data[braking, COLUMN[name]]
        for name in ("target_rpm_left", "pressure_cmd_mpa_left", "retarder_cmd_pct_left")
    )
    assert target[np.argmax(pressure > 0)] == pytest.approx(1200.0, abs=2.0)
    assert target[np.argmax(retarder == 0)] == pytest.approx(700.0, abs=2.0)


def test_the_twins_truth_is_a_field_of_the_run_and_its_report_carries_it(service):
    """Pads 10 % strong on a nominal twin, a dry run: it fails, the report points at the brake
    model and shows the truth the twin had; bad truths are one 422 naming the field."""
    with service.client("tech") as tech:
        body = {**FIRST_STOP, "twin_truth": "nominal", "twin_set": {"brake_mu_scale": 1.1}}
        source = create(tech, **body)
        stored = tech.get(f"/api/v1/runs/{source}").json()["settings"]["twin"]
        assert stored == {**TwinTruth.nominal().as_json(), "brake_mu_scale": 1.1}
        run = wait_end(tech, tech.post(f"/api/v1/runs/{source}/dry-run").json()["id"], 60)
        report = tech.get(f"/api/v1/runs/{run['id']}/report").json()
        assert report["verdict"] == "fail"
        assert report["configuration"]["settings"]["twin"] == stored
        (stop,) = report["results"]
        assert "brake model's calibration" in stop["attribution"]
        assert stop["fidelity"]["speed_e_max"] < 0.01  # the load simulation followed
        page = tech.get(f"/api/v1/runs/{run['id']}/report.html").text
        for heading in ("What E rests on", "Load-simulation fidelity", "The twin's truth"):
            assert heading in page, heading
        assert "The paper's Figs. 26–28" in page
        paper = tech.get(f"/api/v1/runs/{run['id']}/paper-figures").json()
        assert list(paper["figures"]) == ["fig-26", "fig-27", "fig-28"]
        # one stop from 1500 rpm: its start, then 1000 and 500 rpm (the blending's stages)
        assert len(paper["figures"]["fig-27"]["layout"]["shapes"]) == 3
        for bad, field in (
            ({"twin_set": {"brake_mu_scale": 9.0}}, "twin_set.brake_mu_scale"),
            ({"twin_set": {"pad_mu": 1.0}}, "twin_set.pad_mu"),
            ({"twin_set": {"seed": 1.5}}, "twin_set.seed"),
            ({"seed": 3, "twin_set": {"seed": 4}}, "twin_set.seed"),  # two seeds that differ
            ({"twin_truth": "perfect"}, "twin_truth"),
            ({"clock": "realtime", "twin_set": {"brake_mu_scale": 1.1}}, "twin_set"),
        ):
            r = tech.post("/api/v1/runs", json={**FIRST_STOP, **bad})
            assert r.status_code == 422, (bad, r.text)
            assert field in json.dumps(r.json()), (bad, r.text)
        seeded = create(tech, **FIRST_STOP, twin_set={"seed": 5})
        assert tech.get(f"/api/v1/runs/{seeded}").json()["settings"]["seed"] == 5
