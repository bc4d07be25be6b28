"""A calibration's gain and offset act on the bench's raw readings as they arrive (issue 18):
a dry run with the disc thermometers offset by 5 °C records exactly 5 °C more, and nothing
else changes (the temperatures feed no controller)."""

from __future__ import annotations

import dataclasses
from datetime import UTC, datetime, timedelta

import numpy as np

from tests.plans import SHORT
from trackbench.contracts.calibration import SENSORS, state
from trackbench.contracts.channels import CHANNELS
from trackbench.worker.run import dry_run
from trackbench.worker.settings import LoopSettings

TEMPERATURES = [CHANNELS.index(f"disc_temp_c_{side}") for side in ("left", "right")]


def test_an_offset_moves_its_channel_by_exactly_that_and_nothing_else():
    plain = dry_run(SHORT, LoopSettings(seed=2)).data
    offset = (SENSORS["temperature_left"], 1.0, 5.0), (SENSORS["temperature_right"], 1.0, 5.0)
    calibrated = dry_run(SHORT, dataclasses.replace(LoopSettings(seed=2), calibration=offset)).data
    assert calibrated.shape == plain.shape
    np.testing.assert_allclose(calibrated[:, TEMPERATURES], plain[:, TEMPERATURES] + 5.0)
    others = [k for k in range(len(CHANNELS)) if k not in TEMPERATURES and CHANNELS[k] != "loop_us"]
    np.testing.assert_array_equal(calibrated[:, others], plain[:, others])


def test_a_calibration_is_due_soon_at_90_percent_and_overdue_after():
    done = datetime(2026, 1, 1, tzinfo=UTC)
    due = done + timedelta(days=100)
    assert state(done, due, done + timedelta(days=89)) == "ok"
    assert state(done, due, done + timedelta(days=90)) == "calibrate soon"
    assert state(done, due, due) == "overdue"
    assert state(None, None, done) == "not calibrated"
