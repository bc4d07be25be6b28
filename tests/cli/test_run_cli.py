"""`trackbench run` as a user types it: a dry run's JSON, bad input as one sentence and exit 2,
a twin defect the verdict catches, stops and seed selected as the API selects them."""

from __future__ import annotations

import contextlib
import json
import os
import pty
import re
import subprocess

import pytest

from tests.conftest import TRACKBENCH
from trackbench.analysis.stop_result import ACCEPTANCE_LIMIT
from trackbench.bench.truth import TwinTruth

pytestmark = pytest.mark.system


def test_trackbench_run_dry_run_json_and_bad_input(trackbench, tmp_path):
    plan = tmp_path / "short.json"
    plan.write_text(
        json.dumps(
            {
                "name": "short",
                "steps": [
                    {"kind": "spin_up", "speed_rpm": 600, "settle_s": 0.2},
                    {"kind": "brake"},
                ],
            }
        )
    )
    done = trackbench("run", "--plan", str(plan), "--dry-run", "--json")
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["outcome"] == "completed" and len(out["stops"]) == 1
    stop = out["stops"][0]
    assert set(stop["e_max"]) == {"left_torque", "right_torque", "speed", "chamber_torque"}
    assert stop["verdict"] == "pass" and stop["e_max"]["speed"] < ACCEPTANCE_LIMIT
    for key in ("e_max_unaligned", "lag_s", "masked", "removed", "fitted_lag_s", "fit_at_bound"):
        assert set(stop[key]) >= {"left_torque", "right_torque"}, key
    assert stop["lag_s"]["left_torque"] == 0.001  # lockstep: the link's one period, measured
    # the chamber torque in N·m too, where T_d is too small for a relative E (no lock here)
    assert stop["e_max"]["chamber_torque"] is None
    assert (
        0.0 < stop["difference_rms"]["chamber_torque"] <= stop["difference_peak"]["chamber_torque"]
    )
    assert set(stop["fidelity"]) >= {"speed_e_max", "inertia_error", "rig_inertia_error"}
    assert set(stop["brake_model"]) == {"left", "right"} and stop["attribution"] == ""
    assert out["twin"] == TwinTruth().as_json()  # the twin as built, by default
    assert set(out["loop"]) >= {"period_p50_us", "period_p99_us", "deadline_misses", "stalls"}
    assert set(out["bus"]) >= {"load", "frames_per_s"}
    # every refusal: tests/cli/test_refusals.py (in process); one through the console script
    bad = trackbench("run", "--plan", str(plan), "--stops", "1,10", "--dry-run")
    assert bad.returncode == 2 and "--stops" in bad.stderr and bad.stdout == "", bad.stderr


def test_trackbench_run_twin_set_injects_a_defect_the_verdict_catches(trackbench):
    """A nominal twin whose torque meters read 10 ms late: the stop fails, the fitted lag says
    ≈ 10 ms beyond the link's, and the run's JSON carries the truth it ran with."""
    args = ["--plan", "paper", "--stops", "3", "--dry-run", "--json", "--twin-truth", "nominal"]
    clean = json.loads(trackbench("run", *args).stdout)
    late = json.loads(trackbench("run", *args, "--twin-set", "torque_meter_delay_s=0.01").stdout)
    assert clean["stops"][0]["verdict"] == "pass"
    assert clean["twin"] == TwinTruth.nominal().as_json()
    stop = late["stops"][0]
    assert stop["verdict"] == "fail" and stop["e_max"]["left_torque"] > 0.2
    assert stop["fitted_lag_s"]["left_torque"] == pytest.approx(0.011, abs=0.001)
    assert stop["lag_s"]["left_torque"] == 0.001  # never the fitted one
    assert "trail the reference" in stop["attribution"]
    assert late["twin"]["torque_meter_delay_s"] == 0.01


def test_trackbench_run_stops_and_seed_select_what_runs(trackbench):
    """`--stops 1,3` runs the plan's first and third stops; a seed gives the dry run's
    numbers again, over CAN in lockstep at full speed."""
    runs = [
        json.loads(trackbench("run", "--plan", "paper", "--stops", "1,3", *extra, "--json").stdout)
        for extra in (["--dry-run", "--seed", "7"], ["--pace", "max", "--seed", "7"])
    ]
    for out in runs:
        assert [(s["road"], s["pressure_mpa"]) for s in out["stops"]] == [
            ("horizontal", 1.0),
            ("horizontal", 3.0),
        ]
    assert runs[0]["stops"] == runs[1]["stops"]
    assert runs[1]["loop"]["clock"] == "lockstep" and runs[1]["loop"]["pace"] == "max"


def _on_a_terminal(*args: str) -> tuple[str, str]:
    """`trackbench ARGS` with stderr on a pseudo-terminal, as a person runs it: (stdout,
    what the terminal showed)."""
    terminal, side = pty.openpty()
    proc = subprocess.Popen([str(TRACKBENCH), *args], stdout=subprocess.PIPE, stderr=side)
    os.close(side)
    shown = b""
    with contextlib.suppress(OSError):  # EIO once the command has exited
        while chunk := os.read(terminal, 4096):
            shown += chunk
    os.close(terminal)
    stdout, _ = proc.communicate(timeout=60)
    return stdout.decode(), shown.decode()


def test_trackbench_run_shows_its_progress_on_a_terminal_and_never_prints_none(trackbench):
    args = ("run", "--plan", "paper", "--stops", "1,4", "--dry-run")
    stdout, shown = _on_a_terminal(*args)
    line = r"stop 1 of 2 · step 2 of 6 \(brake\) · \d:\d\d elapsed, ≈ \d:\d\d left"
    assert re.search(line, shown), shown  # spin up, brake, wait for each stop
    assert "stop 2 of 2 · step 5 of 6 (brake)" in shown and shown.endswith("\r\x1b[K")
    assert "horizontal      1.0   " in stdout and "(1.70%)" in stdout and "(2.30%)" in stdout
    assert "in this process: no loop timing, no bus" in stdout
    piped = trackbench(*args)  # no terminal: the result alone
    assert piped.stderr == "" and "None" not in piped.stdout
    assert piped.stdout.splitlines()[1:4] == stdout.splitlines()[1:4]
    lockstep = trackbench("run", "--plan", "paper", "--stops", "1", "--pace", "max")
    assert "lockstep at pace max" in lockstep.stdout and "None" not in lockstep.stdout
