"""A stop's two questions and what each figure rests on (analysis/stops.py, issue 13).

Synthetic stops, built from the nominal brake model: a line pressure rising through the line's
lag, the mechanical torque it gives, a falling speed. The "bench" is that stop with one known
defect — read late, braking harder, a spike — and each test shows the figure that should move,
moving, and the others not.
"""

from __future__ import annotations

import numpy as np
import pytest

from trackbench.analysis.reference import ReferenceStop
from trackbench.analysis.stops import (
    FIT_BOUND_S,
    MAX_LAG_PERIODS,
    brake_model_deviation,
    command_lag,
    compare_stop,
    fidelity,
    motor_at_limit_s,
)
from trackbench.contracts.channels import CHANNELS, COLUMN
from trackbench.physics import TABLE2_ROADS
from trackbench.physics import brakes as brk
from trackbench.physics.brakes import PA_PER_MPA, RPM_PER_RAD_S
from trackbench.worker.settings import LoopSettings

SETTINGS = LoopSettings()
PERIOD_S = SETTINGS.period_s
N = 4000
ONSET = 500  # samples: the pressure command's step
PRESSURE_MPA = 2.0
SIDES = ("left", "right")


def pressure_mpa() -> np.ndarray:
    """The line pressure: the command's step through the line's first-order lag."""
    t = np.clip(np.arange(N) - ONSET, 0, None) * PERIOD_S
    tau = SETTINGS.brakes.pressure_time_constant_s
    return np.where(np.arange(N) >= ONSET, PRESSURE_MPA * (1.0 - np.exp(-t / tau)), 0.0)


def speed_rpm() -> np.ndarray:
    return np.linspace(1500.0, 100.0, N)


def model_torque() -> np.ndarray:
    """The nominal mechanical brake's torque at that pressure (cold disc)."""
    return np.array(
        [brk.mechanical_torque(SETTINGS.brakes, p * PA_PER_MPA) for p in pressure_mpa()]
    )


def rows_of(torque: np.ndarray, shift: int = 0) -> np.ndarray:
    """Recorded rows of a stop whose torque meters read `torque`, `shift` samples late; the
    bench follows its emulated vehicle exactly, the motor far from its limit."""
    rows = np.zeros((N, len(CHANNELS)))
    late = np.concatenate([np.zeros(shift), torque[: N - shift]]) if shift else torque
    rows[:, COLUMN["t_s"]] = np.arange(N) * PERIOD_S
    for side in SIDES:
        rows[:, COLUMN[f"brake_torque_nm_{side}"]] = late
        rows[:, COLUMN[f"speed_rpm_{side}"]] = speed_rpm()
        rows[:, COLUMN[f"target_rpm_{side}"]] = speed_rpm()
        rows[:, COLUMN[f"line_pressure_mpa_{side}"]] = pressure_mpa()
        rows[:, COLUMN[f"pressure_cmd_mpa_{side}"]] = np.where(np.arange(N) >= ONSET, 2.0, 0.0)
        rows[:, COLUMN[f"disc_temp_c_{side}"]] = 25.0
    return rows


def reference(torque: np.ndarray) -> ReferenceStop:
    speed = speed_rpm()
    return ReferenceStop(
        TABLE2_ROADS["horizontal"], PRESSURE_MPA, speed, speed, torque, torque, np.zeros(N)
    )


@pytest.mark.parametrize("delay", [0.0, 1.0, 1.4, 2.0, 7.6])
def test_command_lag_finds_a_shift_of_a_lagged_step(delay: float) -> None:
    t = np.arange(N, dtype=np.float64)
    step = lambda d: np.clip(1.0 - np.exp(-np.clip(t - ONSET - d, 0, None) / 100.0), 0, 1)  # noqa: E731
    assert command_lag(step(delay), step(0.0), 20) == pytest.approx(delay, abs=0.05)


def test_the_measured_lag_is_applied_and_the_unaligned_e_given_beside_it() -> None:
    """A bench one period late, told so: E is the model's, the unaligned E shows the shift."""
    torque = model_torque()
    result = compare_stop(rows_of(torque, shift=1), reference(torque), SETTINGS, PERIOD_S)
    left = result.channels["left_torque"]
    assert left.lag_s == PERIOD_S
    assert left.e_max is not None and left.e_max < 1e-3
    assert left.e_max_unaligned is not None and left.e_max_unaligned > 10 * left.e_max
    assert result.verdict == "pass"
    assert result.as_json()["lag_s"]["left_torque"] == PERIOD_S


def test_a_lag_beyond_three_periods_is_not_applied() -> None:
    """No latency is taken beyond MAX_LAG_PERIODS, whatever the loop says."""
    torque = model_torque()
    result = compare_stop(rows_of(torque, shift=10), reference(torque), SETTINGS, 10 * PERIOD_S)
    assert result.channels["left_torque"].lag_s == pytest.approx(MAX_LAG_PERIODS * PERIOD_S)


def test_a_delay_the_link_does_not_explain_fails_and_is_reported_not_fitted_away() -> None:
    """A torque meter 10 ms late: E is scored with the link's one period only, so the stop fails;
    the fitted lag (≈ 10 ms) is reported and the attribution names a delay."""
    torque = model_torque()
    result = compare_stop(rows_of(torque, shift=11), reference(torque), SETTINGS, PERIOD_S)
    assert result.verdict == "fail"
    assert result.e_max["left_torque"] > 0.05
    assert result.fitted_lag_s["left_torque"] == pytest.approx(0.011, abs=0.0005)
    assert result.fit_at_bound == {"left_torque": False, "right_torque": False}
    assert "trail the reference by +10.0 ms" in result.attribution


def test_a_fit_at_its_bound_is_flagged() -> None:
    torque = model_torque()
    shift = round(FIT_BOUND_S / PERIOD_S) + 20
    result = compare_stop(rows_of(torque, shift=shift), reference(torque), SETTINGS, PERIOD_S)
    assert result.fit_at_bound["left_torque"] is True
    assert result.as_json()["fit_at_bound"]["right_torque"] is True


def test_brakes_stronger_than_their_model_fail_and_point_at_the_brake_model() -> None:
    """Pads 10 % above the model: E ≈ 10 %, the brake check reads +10 %, the report says that
    E measures the brake model's calibration here."""
    torque = model_torque()
    rows = rows_of(1.1 * torque)
    result = compare_stop(rows, reference(torque), SETTINGS, 0.0)
    assert result.e_max["left_torque"] == pytest.approx(0.10, abs=0.005)
    assert result.brake_model["left"] == pytest.approx(0.10, abs=0.002)
    assert brake_model_deviation(rows_of(torque), "left", SETTINGS.brakes) == pytest.approx(0.0)
    assert result.verdict == "fail"
    assert "brake model's calibration" in result.attribution


def test_the_brake_check_uses_the_fade_at_the_recorded_disc_temperature() -> None:
    """A hot disc (550 °C, 100 K past the onset) brakes 10 % less: the model, faded as well,
    agrees with it."""
    rows = rows_of(0.9 * model_torque())
    for side in SIDES:
        rows[:, COLUMN[f"disc_temp_c_{side}"]] = 550.0
    assert brake_model_deviation(rows, "left", SETTINGS.brakes) == pytest.approx(0.0, abs=1e-9)


def test_spikes_are_removed_and_the_counts_reported() -> None:
    torque = model_torque()
    rows = rows_of(torque)
    rows[2000, COLUMN["brake_torque_nm_left"]] += 3000.0
    out = compare_stop(rows, reference(torque), SETTINGS, 0.0).as_json()
    assert out["removed"]["left_torque"] > out["removed"]["right_torque"]  # the spike's side
    assert out["masked"]["left_torque"] > ONSET  # before the brake acts: below 10 % of peak
    assert out["e_max"]["left_torque"] < 0.01  # the spike does not reach E


def test_fidelity_reports_a_bench_that_does_not_follow_its_vehicle() -> None:
    rows = rows_of(model_torque())
    assert fidelity(rows, SETTINGS).speed_e_max == pytest.approx(0.0)  # type: ignore[union-attr]
    for side in SIDES:
        rows[:, COLUMN[f"speed_rpm_{side}"]] *= 1.08
    result = fidelity(rows, SETTINGS)
    assert result is not None and result.speed_e_max == pytest.approx(0.08, abs=1e-3)


def test_the_rig_inertia_fit_reads_the_inertia_that_turned() -> None:
    """A rig whose spindles decelerate under motor, brake and friction torque as a rig 5 %
    heavier than nominal would: the fit reads +5 %."""
    bench = SETTINGS.bench
    nominal = bench.inertia((True,) * len(bench.flywheels_kgm2))
    torque = model_torque()
    rows = rows_of(torque)
    w = 1500.0 / RPM_PER_RAD_S
    motor = 300.0
    for k in range(N):
        for side in SIDES:
            rows[k, COLUMN[f"speed_rpm_{side}"]] = w * RPM_PER_RAD_S
            rows[k, COLUMN[f"motor_torque_nm_{side}"]] = motor
        net = motor - torque[k] + bench.friction.torque(w)
        w += net / (1.05 * nominal) * PERIOD_S
    result = fidelity(rows, SETTINGS)
    assert result is not None and result.rig_inertia_error == pytest.approx(0.05, abs=0.002)


def test_time_at_the_motors_limit_is_counted() -> None:
    rows = rows_of(model_torque())
    limit = SETTINGS.bench.motor.torque_limit_nm
    rows[1000:1250, COLUMN["motor_cmd_nm_right"]] = -limit
    assert motor_at_limit_s(rows, SETTINGS) == pytest.approx(0.25)
