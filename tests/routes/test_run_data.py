"""A run's samples in process: reduced reads keep every extreme, full resolution is capped with
a 422 naming `points`, exports and compare carry the run's digest, a running run has no report
yet."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from tests.routes.conftest import Api, build
from trackbench.analysis.record import SampleDigest
from trackbench.contracts.channels import CHANNELS, COLUMN
from trackbench.store.models import Run
from trackbench.store.queries import append_chunk

pytestmark = pytest.mark.api
SECONDS, RATE_HZ = 3, 1000


def recorded(api: Api, status: str = "completed", seed: int = 0) -> tuple[int, np.ndarray]:
    """A run with SECONDS of noisy samples in 1 s chunks, stored as the recorder would."""
    run_id = api.post("tech", "/runs", json={"plan": "paper", "stops": [1]}).json()["id"]
    rows = np.random.default_rng(seed).normal(size=(SECONDS * RATE_HZ, len(CHANNELS)))
    rows[:, 0] = np.arange(len(rows)) / RATE_HZ
    with api.store.session() as s:
        for seq in range(SECONDS):
            append_chunk(s, run_id, seq, rows[seq * RATE_HZ : (seq + 1) * RATE_HZ])
        s.get(Run, run_id).status = status  # type: ignore[union-attr]
    return run_id, rows


def test_reduced_data_keeps_every_extreme_of_each_channel(api: Api):
    run_id, rows = recorded(api)
    names = "brake_torque_nm_left,speed_rpm_right"
    data = api.get("boss", f"/runs/{run_id}/data", params={"points": 200, "channels": names})
    body = data.json()
    assert body["samples"] == len(rows) and body["decimated"] and len(body["t_s"]) == 200
    for name in names.split(","):
        kept = np.array(body["channels"][name])
        column = rows[:, COLUMN[name]]
        assert kept.max() == column.max() and kept.min() == column.min()


def test_a_window_at_full_resolution_is_the_samples_themselves(api: Api):
    run_id, rows = recorded(api)
    body = api.get(
        "boss", f"/runs/{run_id}/data", params={"channels": "radius_m", "t0_s": 0.5, "t1_s": 1.5}
    ).json()
    inside = (rows[:, 0] >= 0.5) & (rows[:, 0] <= 1.5)
    assert body["samples"] == inside.sum() and not body["decimated"]
    assert body["channels"]["radius_m"] == rows[inside, COLUMN["radius_m"]].tolist()


def test_full_resolution_over_the_cap_is_refused_naming_points(tmp_path, database_url):
    for api in build(tmp_path, database_url, max_full_values=10_000):
        run_id, _ = recorded(api)
        r = api.get("boss", f"/runs/{run_id}/data")
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "points"]
        assert api.get("boss", f"/runs/{run_id}/data", params={"points": 100}).status_code == 200


def test_the_csv_export_and_the_report_carry_the_runs_digest(api: Api):
    run_id, rows = recorded(api)
    digest = SampleDigest().update(rows)
    text = api.get("boss", f"/runs/{run_id}/export.csv").text
    meta = dict(line[2:].split(": ", 1) for line in text.splitlines() if line.startswith("# "))
    assert meta["raw_sha256"] == digest.raw and meta["samples"] == str(len(rows))
    header, *lines = [row for row in csv.reader(io.StringIO(text)) if not row[0].startswith("#")]
    values = np.array([[float(v) for v in row] for row in lines])
    assert header == list(CHANNELS)
    assert np.array_equal(values, rows)
    report = api.get("boss", f"/runs/{run_id}/report").json()
    assert report["run"]["raw_sha256"] == digest.raw
    assert report["run"]["bench_sha256"] == digest.bench


def test_compare_gives_each_runs_digest_and_its_reduced_channels(api: Api):
    (first, a), (second, b) = recorded(api, seed=1), recorded(api, seed=2)
    r = api.get("boss", "/runs/compare", params={"ids": [first, second], "points": 100})
    runs = r.json()["runs"]
    assert [x["report"]["run"]["raw_sha256"] for x in runs] == [
        SampleDigest().update(a).raw,
        SampleDigest().update(b).raw,
    ]
    assert all(len(x["data"]["t_s"]) == 100 for x in runs)


def test_a_running_run_has_samples_but_no_report_yet(api: Api):
    run_id, _ = recorded(api, status="running")
    assert api.get("boss", f"/runs/{run_id}/report").status_code == 409
    assert api.get("boss", f"/runs/{run_id}/data", params={"points": 10}).status_code == 200
