"""The brakes' trend (loadsim/trend.py): the quadratic fit's level and slope at the newest sample,
exact on a parabola, its noise gain, and the sliding moments equal to the fit summed afresh."""

from __future__ import annotations

import math
import random

import pytest

from trackbench.loadsim.trend import Trend, fit_weights, moment_weights
from trackbench.physics.validation import ParameterError

PERIOD_S = 1e-3


def direct(samples: list[float], weights: tuple[float, ...]) -> float:
    return math.fsum(w * x for w, x in zip(weights, samples[-len(weights) :], strict=True))


def test_on_a_parabola_the_level_and_slope_are_exact():
    trend = Trend(41, PERIOD_S)
    for k in range(200):
        t = k * PERIOD_S
        trend.update(3.0 + 50.0 * t - 400.0 * t * t)
    t = 199 * PERIOD_S
    assert trend.level == pytest.approx(3.0 + 50.0 * t - 400.0 * t * t, abs=1e-9)
    assert trend.slope == pytest.approx(50.0 - 800.0 * t, abs=1e-6)


def test_a_signal_seen_first_is_taken_as_held():
    trend = Trend(41, PERIOD_S)
    assert trend.update(120.0) == pytest.approx(0.0, abs=1e-9)
    assert trend.level == pytest.approx(120.0)


def test_the_moment_weights_draw_the_fits_weights():
    level, slope = fit_weights(41, PERIOD_S)
    for weights, poly in zip((level, slope), moment_weights(41, PERIOD_S), strict=True):
        drawn = [poly[0] + poly[1] * j + poly[2] * j * j for j in range(41)]
        assert drawn == pytest.approx(list(weights), rel=1e-9, abs=1e-9 * max(map(abs, weights)))


def test_the_sliding_moments_stay_the_fit_over_a_long_noisy_run():
    """10⁵ samples of a 1 kN·m brake with 5 N·m noise: the sliding level and slope equal the
    41-tap fit summed afresh (rounding only: 1e-8 N·m and 2e-6 N·m/s measured; without the
    periodic re-sum 2e-4 and 0.03)."""
    rng = random.Random(7)
    trend = Trend(41, PERIOD_S)
    level_w, slope_w = fit_weights(41, PERIOD_S)
    seen: list[float] = []
    worst_level = worst_slope = 0.0
    for k in range(100_000):
        x = 1000.0 * math.sin(k * 1e-4) + rng.gauss(0.0, 5.0)
        seen = seen or [x] * 41  # the trend's window: its first sample held
        seen.append(x)
        trend.update(x)
        if k % 997 == 0 or k > 99_900:
            worst_level = max(worst_level, abs(trend.level - direct(seen, level_w)))
            worst_slope = max(worst_slope, abs(trend.slope - direct(seen, slope_w)))
        del seen[0]
    assert worst_level < 1e-6 and worst_slope < 1e-4, (worst_level, worst_slope)


def test_the_noise_gain_is_the_weights_norm():
    """One sample's σ reaches the slope as σ·sqrt(Σw²): 0.05/Ts for 41 samples (axle_loop)."""
    _, slope = fit_weights(41, PERIOD_S)
    assert math.sqrt(sum(w * w for w in slope)) * PERIOD_S == pytest.approx(0.05, abs=0.005)


def test_fewer_than_three_samples_is_refused():
    with pytest.raises(ParameterError, match="samples"):
        Trend(2, PERIOD_S)
