"""The hard axle identified from a differential multisine (issue 14): exact on the relation it
fits, within its stated accuracy on the noisy two-spindle plant, refused when the data do not
hold a shaft."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from trackbench.loadsim import Axle, AxleBench, Bench
from trackbench.loadsim.shaft_identification import (
    AVERAGED_PERIODS,
    EXCITATION_RMS_NM,
    LINES,
    DriveFit,
    excitation,
    fit_drive_lag,
    fit_shaft,
    identify_offline,
    periods_in_samples,
)

H = 0.001
J = 97.5  # each side with every flywheel engaged
REDUCED = J / 2
CONFIGURED = Axle()


def identify(axle: Axle, seed: int) -> tuple[float, float, object]:
    """The experiment on the plant at 1500 rpm, open loop; the fit and the peak shaft torque."""
    rig = AxleBench.at_speed(Bench(), axle, (J, J), 157.0, seed=seed)
    fit, _, peak = identify_offline(rig, REDUCED, CONFIGURED)
    return fit.stiffness_nm_rad, fit.damping_nm_s, (fit, peak)


def drive_fit(lag_s: float, axle: Axle, seed: int, stale: int = 0) -> DriveFit:
    """The experiment on a plant whose drives lag `lag_s`, its measurements read `stale`
    periods late (the lockstep link: 1)."""
    bench = Bench()
    bench = replace(bench, motor=replace(bench.motor, lag_s=lag_s))
    rig = AxleBench.at_speed(bench, axle, (J, J), 157.0, seed=seed)
    return identify_offline(rig, REDUCED, CONFIGURED, stale_periods=stale)[1]


def test_the_excitation_has_its_lines_and_its_rms():
    x = excitation(H)
    assert len(x) == periods_in_samples(H) == 250
    assert math.isclose(float(np.sqrt(np.mean(x**2))), EXCITATION_RMS_NM, rel_tol=1e-9)
    spectrum = np.abs(np.fft.rfft(x))
    assert np.all(spectrum[1 : LINES + 1] > 1e3)
    assert spectrum[0] < 1e-6 and np.all(spectrum[LINES + 1 :] < 1e-6)


def test_a_period_that_does_not_divide_the_excitation_still_gets_lines_below_nyquist():
    assert periods_in_samples(0.0003) == 833
    assert periods_in_samples(0.01) == 25 > 2 * LINES


def exact(k: float, c: float) -> tuple[np.ndarray, np.ndarray]:
    """Noise-free periodic ω_d and its torque, the twist integrated as the filter's model has it;
    the first period dropped (its constant twist is a DC offset the lines do not see)."""
    n = periods_in_samples(H)
    t = np.arange((1 + AVERAGED_PERIODS) * n)
    rate = sum(np.cos(2 * math.pi * h * t / n + h) for h in range(1, LINES + 1)) * 0.01
    torque = k * np.cumsum(rate) * H + c * rate
    return torque[n:], rate[n:]


def test_the_fit_is_exact_on_the_relation_it_fits():
    k, c = 1.7e5, 2300.0
    fit = fit_shaft(*exact(k, c), H, REDUCED, CONFIGURED)
    assert fit.stiffness_nm_rad == pytest.approx(k, rel=1e-9)
    assert fit.damping_nm_s == pytest.approx(c, rel=1e-9)
    assert fit.damping_ratio == pytest.approx(c / (2 * math.sqrt(k * REDUCED)), rel=1e-9)
    assert fit.residual < 1e-9 and fit.accepted


@pytest.mark.parametrize("scale", [0.5, 1.0, 2.0])
@pytest.mark.parametrize("ratio", [0.1, 0.3, 0.5])
def test_the_plant_shaft_is_found_within_the_stated_accuracy(scale, ratio):
    """The module's claim, over five seeds each: k within 5 %, c within 7 %, the shaft never
    above 1.2 kN·m."""
    axle = Axle(stiffness_nm_rad=2e5 * scale, damping_ratio=ratio)
    c_true = 2 * ratio * math.sqrt(axle.stiffness_nm_rad * REDUCED)
    for seed in range(5):
        k, c, (fit, peak) = identify(axle, seed)
        assert fit.accepted, fit.reason
        assert abs(k / axle.stiffness_nm_rad - 1) < 0.05
        assert abs(c / c_true - 1) < 0.07
        assert peak < 1200.0
        assert fit.axle(CONFIGURED).stiffness_nm_rad == k


def test_a_meter_that_reads_no_shaft_is_refused():
    """Independent sides: the meter reads its noise only. The fit is not used and says why."""
    _, _, (fit, _) = identify(Axle(mode="independent"), 0)
    assert not fit.accepted
    assert "residual" in fit.reason
    assert fit.axle(CONFIGURED) is CONFIGURED
    assert "not used" in fit.describe(CONFIGURED)


def test_a_stiffness_outside_the_plausible_range_is_refused():
    """A shaft 20× stiffer than configured: a wrong configuration, not a shaft to follow."""
    fit = fit_shaft(*exact(4e6, 2300.0), H, REDUCED, CONFIGURED)
    assert fit.residual < 1e-9 and not fit.accepted
    assert "outside" in fit.reason


def test_a_negative_damping_is_refused():
    fit = fit_shaft(*exact(2e5, -500.0), H, REDUCED, CONFIGURED)
    assert not fit.accepted and "negative" in fit.reason


@pytest.mark.parametrize("lag_s", [0.002, 0.003, 0.005])
@pytest.mark.parametrize("stale", [0, 1])
def test_the_drives_lag_is_found_behind_the_delay_given(lag_s, stale):
    """Three seeds on shafts k ×0.5…×2: τ_m within 0.15 ms (measured: within 0.11 ms), with
    the plant's own period of delay and with the lockstep link's one more."""
    for seed, scale in enumerate((0.5, 1.0, 2.0)):
        drive = drive_fit(
            lag_s, Axle(stiffness_nm_rad=2e5 * scale, damping_ratio=0.36), seed, stale
        )
        assert drive.accepted, drive.reason
        assert drive.delay_periods == 1 + stale
        assert abs(drive.lag_s - lag_s) < 1.5e-4
        lagged = drive.bench(Bench())
        assert lagged.motor.lag_s == drive.lag_s and "behind" in drive.describe(0.002)


def test_a_drive_lag_from_data_without_a_drive_is_refused():
    """Independent sides hold no shaft to carry the motors' torque to the meter: refused, and
    the configured bench is kept."""
    n = periods_in_samples(H) * AVERAGED_PERIODS
    rng = np.random.default_rng(1)
    drive = fit_drive_lag(
        rng.normal(0, 5, n),
        rng.normal(0, 0.01, n),
        np.tile(excitation(H), AVERAGED_PERIODS),
        H,
        REDUCED,
    )
    assert not drive.accepted and drive.reason
    assert drive.bench(Bench()) == Bench()
    assert "not used" in drive.describe(0.002)
