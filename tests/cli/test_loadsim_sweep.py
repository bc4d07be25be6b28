"""The loadsim sweep's pieces: which pressures, the progress line, the table's cells."""

from __future__ import annotations

import io

import pytest

from trackbench.cli.errors import UsageError
from trackbench.cli.loadsim_sweep import SweepProgress, pressures, sweep_table


def test_pressures_are_section_5_3s_one_a_list_or_all():
    assert pressures("2") == (2.0,)
    assert pressures("3,1,3") == (3.0, 1.0)
    assert pressures("all") == (1.0, 2.0, 3.0)
    for bad in ("4", "1,,2", "two"):
        with pytest.raises(UsageError, match="expected 1, 2 or 3"):
            pressures(bad)


def test_the_progress_line_counts_stops_and_estimates_from_those_done(monkeypatch):
    now = iter([0.0, 0.0, 4.0])
    monkeypatch.setattr("trackbench.cli.loadsim_sweep.time.monotonic", lambda: next(now))
    out = io.StringIO()
    shown = SweepProgress(3, out)
    shown.stop(1, 1.0)
    shown.stop(2, 2.0)
    shown.done()
    text = out.getvalue()
    assert "stop 1 of 3 (1 MPa) · 0:00 elapsed, time left …" in text
    assert "stop 2 of 3 (2 MPa) · 0:04 elapsed, ≈ 0:08 left" in text
    assert text.endswith("\r\x1b[K")


def test_figures_that_do_not_apply_read_n_a_and_the_axles_motor_peak_is_its_larger_side():
    single = {
        "pressure_mpa": 1.0,
        "speed_e_max": 0.0002,
        "peak_motor_torque_nm": 1755.0,
        "inertia_error": 0.0001,
    }
    axle = single | {
        "pressure_mpa": 2.0,
        "chamber_torque_e_max": None,
        "chamber_torque_rms_error_nm": None,
        "peak_transfer_torque_nm": 110.4,
        "peak_motor_torque_nm": {"left": 1700.0, "right": 1739.4},
    }
    rows = sweep_table([single, axle]).splitlines()[2:]
    assert rows[0].split() == ["1.0", "0.02%", "(0.90%)", "n/a", "n/a", "n/a", "1755", "0.01%"]
    assert rows[1].split() == ["2.0", "0.02%", "(0.90%)", "n/a", "n/a", "110", "1739", "0.01%"]
