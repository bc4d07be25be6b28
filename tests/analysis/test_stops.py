"""Aligning a stop's bench series with its reference before E (analysis/stops.py).

Synthetic stops: a reference brake torque answering its commands (a retarder at once, a
mechanical brake through a 0.1 s lag, as the twin's models do), and a bench that answers each
command after its own delay, as a bench on its own clock does over CAN.
"""

from __future__ import annotations

import numpy as np
import pytest

from trackbench.analysis.error import relative_error
from trackbench.analysis.reference import ReferenceStop
from trackbench.analysis.stops import (
    BRAKE_COMMANDS,
    aligned_positions,
    command_lag,
    command_steps,
    compare_stop,
    read_at,
)
from trackbench.contracts.channels import CHANNELS, COLUMN
from trackbench.physics import TABLE2_ROADS

PERIOD_S = 0.001
N = 6000
ONSET, RELEASE = 2500, 4500  # samples: mechanical brake on, retarder off
RETARDER_NM, MECHANICAL_NM, TAU_S = 500.0, 5000.0, 0.1


def answer(delay_onset: float, delay_release: float) -> np.ndarray:
    """One side's brake torque when the onset arrives `delay_onset` samples late and the
    release `delay_release` samples late (fractions allowed)."""
    t = np.arange(N, dtype=np.float64)
    onset = np.clip(t - ONSET - delay_onset, 0.0, None)
    mechanical = MECHANICAL_NM * (1.0 - np.exp(-onset * PERIOD_S / TAU_S))
    retarder = np.where(t < RELEASE + delay_release, RETARDER_NM, 0.0)
    return retarder + mechanical


def commands() -> np.ndarray:
    """The recorded brake commands: pressure left/right (MPa), retarder left/right (%)."""
    c = np.zeros((N, len(BRAKE_COMMANDS)))
    c[ONSET:, 0:2] = 2.0
    c[:RELEASE, 2:4] = 100.0
    return c


def stop_rows(torque: np.ndarray, noise: np.random.Generator | None = None) -> np.ndarray:
    """Recorded rows of one stop: the commands, both sides' torque, a falling speed."""
    rows = np.zeros((N, len(CHANNELS)))
    rows[:, [COLUMN[name] for name in BRAKE_COMMANDS]] = commands()
    for side in ("left", "right"):
        measured = torque + (noise.normal(0.0, 5.0, N) if noise else 0.0)
        rows[:, COLUMN[f"brake_torque_nm_{side}"]] = measured
        rows[:, COLUMN[f"speed_rpm_{side}"]] = np.linspace(1500.0, 100.0, N)
    return rows


def reference(torque: np.ndarray) -> ReferenceStop:
    speed = np.linspace(1500.0, 100.0, N)
    return ReferenceStop(TABLE2_ROADS["horizontal"], 2.0, speed, speed, torque, torque, np.zeros(N))


@pytest.mark.parametrize("delay", [0.0, 1.0, 1.4, 2.0, 7.6])
def test_command_lag_finds_a_shift_of_a_lagged_step(delay: float) -> None:
    ref = answer(0.0, 0.0)[ONSET - 50 : ONSET + 300]
    bench = answer(delay, delay)[ONSET - 50 : ONSET + 300]
    assert command_lag(bench, ref) == pytest.approx(delay, abs=0.05)


def test_command_steps_start_the_stop_and_join_the_sides_switching_together() -> None:
    c = commands()
    c[ONSET + 3 :, 1] = 2.0  # the right side switches 3 periods after the left
    c[ONSET : ONSET + 3, 1] = 0.0
    assert command_steps(c, 300) == [0, ONSET, RELEASE]


def test_each_command_keeps_its_own_lag() -> None:
    """Onset one period late, release two: one lag for both would misplace one of the edges."""
    bench, ref = 2 * answer(1.0, 2.0), 2 * answer(0.0, 0.0)
    positions = aligned_positions(bench, ref, commands(), PERIOD_S)
    lags = positions - np.arange(len(positions))
    middle = (ONSET + RELEASE) // 2
    assert lags[ONSET:middle] == pytest.approx(1.0, abs=0.05)
    assert lags[middle : middle + 1000] == pytest.approx(2.0, abs=0.05)
    aligned = read_at(bench, positions)
    window = slice(ONSET, RELEASE + 200)
    assert np.max(np.abs(aligned[window] - ref[: len(aligned)][window])) < 0.05 * RETARDER_NM


def test_a_step_without_answer_takes_the_lag_of_the_answered_ones() -> None:
    """The first segment (brake start with the retarder already on) has no edge to align on."""
    bench, ref = 2 * answer(1.0, 1.0), 2 * answer(0.0, 0.0)
    positions = aligned_positions(bench, ref, commands(), PERIOD_S)
    lags = positions - np.arange(len(positions))
    assert lags[: ONSET // 2] == pytest.approx(1.0, abs=0.05)


def test_e_of_a_stop_whose_commands_arrive_with_different_delays_is_the_noise_only() -> None:
    """The bench's answers late by 1 and 2 periods, measured with the meter's noise: E stays at
    the noise's level (below 1 %); one lag for the whole stop that fits the release, or splits
    the difference, leaves several % at the onset."""
    noise = np.random.default_rng(4)
    bench = answer(1.0, 2.0)
    ref = reference(answer(0.0, 0.0) + noise.normal(0.0, 5.0, N))
    result = compare_stop(stop_rows(bench, noise), 0, N, ref, PERIOD_S)
    assert result.e_max["left_torque"] < 0.01
    assert result.e_max["right_torque"] < 0.01
    for lag in (1.5, 2.0):
        one = relative_error(
            read_at(bench, np.arange(N - 2) + lag), ref.brake_torque_nm_left[: N - 2], 1e3
        )
        assert one.e_max > 0.02
