"""`trackbench model evaluate | simulate` through the real console script."""

from __future__ import annotations

import csv
import io
import json

import pytest
from numpy.testing import assert_allclose

pytestmark = pytest.mark.system

OUTPUT_KEYS = [
    "normal_load_n",
    "adhesion_limit_n",
    "ground_brake_force_n",
    "locked",
    "lock_first",
    "beta_critical_deg",
    "x0_m",
    "y0_m",
    "lambda_m",
    "steering_moment_nm",
    "steering_moment_total_nm",
    "resultant_force_n",
    "radius_m",
    "transfer_torque_nm",
    "warnings",
]
G = 30_000 * 9.81


def evaluate(trackbench, request: dict) -> dict:
    done = trackbench("model", "evaluate", stdin=json.dumps(request))
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    return json.loads(done.stdout)


def test_evaluate_reads_stdin_and_prints_the_contract(trackbench):
    out = evaluate(
        trackbench, {"road": {"phi": [0.45, 0.8]}, "brake_force_n": [80e3, 80e3], "speed_mps": 10}
    )
    assert list(out) == OUTPUT_KEYS
    assert_allclose(out["normal_load_n"], [G / 2, G / 2])
    assert out["locked"] == [True, False] and out["lock_first"] == "side1"
    assert_allclose(out["steering_moment_nm"], 0.4 * G * 4 / 8)
    assert out["steering_moment_total_nm"] == out["steering_moment_nm"]
    assert out["radius_m"] is None  # (F2 − F1)·B/2 < M_μ: straight
    assert out["lambda_m"] == 0.0 and out["warnings"] == []
    assert_allclose(out["transfer_torque_nm"], 0.31 * (80e3 - 0.45 * G / 2) / 2)


def test_evaluate_reads_a_file_argument(trackbench, tmp_path):
    path = tmp_path / "state.json"
    path.write_text(json.dumps({"road": {"beta_deg": 10}, "brake_force_n": [0, 0], "speed_mps": 0}))
    done = trackbench("model", "evaluate", str(path))
    out = json.loads(done.stdout)
    assert out["y0_m"] > 0 and out["normal_load_n"][0] > out["normal_load_n"][1]
    assert out["steering_moment_total_nm"] < out["steering_moment_nm"]


def test_vehicle_overrides_and_a_turning_vehicle(trackbench):
    out = evaluate(
        trackbench,
        {
            "vehicle": {"lateral_resistance": [0.05, 0.08], "mass_kg": 30000},
            "brake_force_n": [1e5, 1e5],
            "speed_mps": 5,
        },
    )
    assert out["radius_m"] > 0


@pytest.mark.parametrize(
    ("road", "warning", "nulls"),
    [
        ({"beta_deg": 30}, "lateral_sliding", ["lambda_m", "radius_m", "transfer_torque_nm"]),
        ({"alpha_deg": 40}, "partial_contact", ["steering_moment_nm", "steering_moment_total_nm"]),
        ({"beta_deg": 44}, "rollover", ["lambda_m", "transfer_torque_nm"]),
    ],
)
def test_outside_the_model_range_the_output_says_so(trackbench, road, warning, nulls):
    vehicle = {"cg_height_m": 2.0} if warning == "rollover" else {}
    out = evaluate(
        trackbench, {"vehicle": vehicle, "road": road, "brake_force_n": [1e4, 1e4], "speed_mps": 1}
    )
    assert warning in out["warnings"]
    for key in nulls:
        assert out[key] is None
    if warning == "rollover":
        assert out["normal_load_n"] == [None, None] and out["locked"] == [None, None]


def test_bad_input_exits_2_with_one_sentence_naming_the_field(trackbench):
    """Every refusal: tests/cli/test_refusals.py (in process); one through the console script."""
    request = {"brake_force_n": [1e4, 1e4], "speed_mps": 1.0, "vehicle": {"mass_kg": 0}}
    done = trackbench("model", "evaluate", stdin=json.dumps(request))
    assert done.returncode == 2 and done.stdout == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and ": vehicle.mass_kg: " in lines[0] and "expected" in lines[0]


def test_simulate_writes_the_stop_as_csv(trackbench, tmp_path):
    out = tmp_path / "stop.csv"
    done = trackbench(
        "model", "simulate", "--road", "lateral", "--pressure-mpa", "3", "--out", str(out)
    )
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert {
        "t_s",
        "speed_mps",
        "wheel_speed1_rad_s",
        "locked2",
        "radius_m",
        "transfer_torque_nm",
        "heading_rad",
    } <= set(rows[0])
    assert_allclose(float(rows[0]["speed_mps"]), 1500 * 0.10472 / 3.8 * 0.31, rtol=1e-4)
    assert float(rows[-1]["t_s"]) > 2.0
    assert any(row["locked1"] == "True" for row in rows)


def test_simulate_json_to_stdout(trackbench):
    done = trackbench("model", "simulate", "--format", "json", "--pressure-mpa", "2")
    data = json.loads(done.stdout)
    assert data["stopped"] is True
    assert len(data["columns"]["t_s"]) == len(data["columns"]["radius_m"]) > 100
    assert data["columns"]["radius_m"][0] is None  # straight: R = ∞ is null
