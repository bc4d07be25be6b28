"""`trackbench loadsim` through the real console script."""

from __future__ import annotations

import csv
import json

import pytest

pytestmark = pytest.mark.system

KEYS = {"speed_e_max", "speed_rms_error_rad_s", "inertia_error", "masked_samples"}
COLUMNS = [
    "t_s",
    "brake_torque_nm",
    "omega_vehicle_rad_s",
    "omega_bench_rad_s",
    "motor_torque_nm",
    "flywheel_inertia_kgm2",
]


def test_stop_prints_the_summary_and_writes_csv_and_html(trackbench, tmp_path):
    out, plot = tmp_path / "run.csv", tmp_path / "run.html"
    done = trackbench(
        "loadsim",
        "--input",
        "stop",
        "--variant",
        "d",
        "--pressure-mpa",
        "1",
        "--out",
        str(out),
        "--plot",
        str(plot),
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    summary = json.loads(done.stdout)
    assert set(summary) >= KEYS | {"chamber_torque_e_max", "saturated_sides"}
    assert summary["bench"] == "axle"  # the stop's default: both sides on the hard axle
    assert 0 < summary["speed_e_max"] < 0.005 and abs(summary["inertia_error"]) < 0.01
    assert summary["masked_samples"] > 0  # the last 10 % of the speed, near standstill
    assert summary["chamber_torque_e_max"] is None and summary["saturated_sides"] == []
    with out.open() as f:
        rows = list(csv.reader(f))
    assert rows[0][: len(COLUMNS)] == COLUMNS
    assert rows[0][len(COLUMNS) :][-2:] == ["chamber_torque_nm", "transfer_torque_nm"]
    assert len(rows) - 1 == summary["samples"]
    assert float(rows[1][2]) == pytest.approx(1500 * 2 * 3.141592653589793 / 60, rel=1e-6)
    html = plot.read_text()
    # self-contained: plotly.js is embedded (megabytes), no script is fetched from a CDN
    assert "<html>" in html and len(html) > 1_000_000 and '<script src="http' not in html


def test_single_bench_stop_and_a_saturating_axle_stop(trackbench):
    done = trackbench("loadsim", "--bench", "single", "--side", "2")
    assert done.returncode == 0, done.stderr
    single = json.loads(done.stdout)
    assert single["side"] == 2 and "chamber_torque_e_max" not in single
    done = trackbench("loadsim", "--pressure-mpa", "2")
    axle = json.loads(done.stdout)
    assert axle["saturated_sides"] == ["left"] and axle["chamber_torque_e_max"] > 0


def test_ramp_and_square_run(trackbench):
    for name in ("ramp", "square"):
        done = trackbench("loadsim", "--input", name, "--variant", "a")
        assert done.returncode == 0, done.stderr
        assert json.loads(done.stdout)["input"] == name


def test_a_bad_argument_exits_2_with_one_line(trackbench):
    """Every refusal: tests/cli/test_refusals.py (in process); one through the console script."""
    done = trackbench("loadsim", "--pressure-mpa", "4")
    assert done.returncode == 2
    assert done.stdout == ""
    assert len(done.stderr.strip().splitlines()) == 1 and done.stderr.startswith("trackbench")


def test_a_sweep_prints_a_table_with_the_papers_figure_and_no_none(trackbench):
    done = trackbench("loadsim", "--pressure-mpa", "1,2")
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""  # not a terminal: no progress line
    lines = done.stdout.splitlines()
    assert "Table 3" in lines[0] and lines[1].split()[:3] == ["p/MPa", "speed", "E_max"]
    one, two = lines[2:]
    assert one.split()[0] == "1.0" and "(0.90%)" in one and "n/a" in one  # no side saturates
    assert two.split()[0] == "2.0" and "n/a" not in two  # the low side at its limit: chamber E
    assert "None" not in done.stdout
    listed = json.loads(trackbench("loadsim", "--pressure-mpa", "1,2", "--json").stdout)
    assert [r["pressure_mpa"] for r in listed] == [1.0, 2.0]
