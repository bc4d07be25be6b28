"""A measured torque's slope now, from its last samples (the shaft loop's brake trends, issue 14).

The slope at the newest sample of the quadratic least-squares fit over the last N samples (a
Savitzky–Golay differentiator evaluated at the window's end): exact on a parabola, so a brake
torque that rises ever more slowly (the line pressure's first-order lag, τ = 0.1 s) is not read
late. The first-order filter of the backward difference it replaced (3 ms) read the slope
3.5 ms late: 3.5 % high on that rise, and the shaft loop's prediction of T_d three or four periods
on carried it into a standing 7–9 N·m lead of the chamber torque in a 10 N·m/ms ramp
(noise-free, two-spindle plant; with T_d known ahead the same loop's error is 0.0).

Noise: one sample's σ reaches the slope as σ·g/Ts with g = sqrt(Σ w²): 0.47 for N = 9, 0.35 for
11, 0.23 for 15 (the 3 ms filter: 0.53).
"""

from __future__ import annotations

import collections
import functools
import math

import numpy as np

from trackbench.physics.validation import ParameterError, positive


@functools.cache
def fit_weights(samples: int, period_s: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(level, slope) weights, oldest first, with value = Σ w·x: the value and the derivative
    (1/s) at the newest sample of the quadratic least-squares fit over `samples` samples
    `period_s` apart."""
    if not (isinstance(samples, int) and samples >= 3):
        raise ParameterError("samples", "a whole number ≥ 3 (a parabola's three)", samples)
    positive("period_s", period_s)
    t = np.arange(1 - samples, 1, dtype=np.float64)
    fit = np.linalg.pinv(np.vander(t, 3, increasing=True))  # (c0, c1, c2) = fit @ x
    return tuple(float(w) for w in fit[0]), tuple(float(w) / period_s for w in fit[1])


@functools.cache
def moment_weights(samples: int, period_s: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(level, slope) as weights on the window's moments (Σx, Σj·x, Σj²·x), j = 0 the oldest:
    the fit's weights are a parabola in j (`fit_weights`: the rows of (VᵀV)⁻¹Vᵀ), so
    value = Σ (a₀ + a₁j + a₂j²)·x_j = a·(Σx, Σj·x, Σj²·x)."""
    j = np.arange(samples, dtype=np.float64)
    level, slope = (
        tuple(float(c) for c in np.polynomial.polynomial.polyfit(j, weights, 2))
        for weights in fit_weights(samples, period_s)
    )
    return level, slope


class Trend:
    """The running level and slope of one signal: `update` with each period's sample.

    O(1) a sample: the window's moments slide, S₀' = S₀ − x₀ + x, S₁' = S₁ − (S₀ − x₀) + (N−1)·x,
    S₂' = S₂ − 2S₁ + (S₀ − x₀) + (N−1)²·x, and are summed afresh from the window every
    RESUM_SAMPLES: the recursion's triple pole at z = 1 lets a rounding error in S₀ grow
    linearly in S₁ and quadratically in S₂. The two 41-tap dot products it replaced cost
    4.1 µs a brake a period against 0.9 µs (timeit, one host).
    """

    # the level within 1e-8 N·m of the fit summed afresh over 10⁵ samples of a 1 kN·m brake,
    # 2e-4 N·m without re-summing (test_trend); 123 products each 1000 periods
    RESUM_SAMPLES = 1000

    __slots__ = (
        "_count",
        "_last",
        "_level",
        "_m0",
        "_m1",
        "_m2",
        "_samples",
        "_slope",
        "level",
        "slope",
    )

    def __init__(self, samples: int, period_s: float) -> None:
        self._level, self._slope = moment_weights(samples, period_s)
        self._samples: collections.deque[float] = collections.deque(maxlen=samples)
        self._last = float(samples - 1)
        self._count = 0
        self._m0 = self._m1 = self._m2 = 0.0
        self.level = self.slope = 0.0

    def update(self, value: float) -> float:
        """The slope with `value` the newest sample; 0 until the window is full (a signal seen
        for the first time is taken as having held its first value)."""
        samples = self._samples
        if not samples:  # the moments are summed afresh below: _count starts at 0
            samples.extend([value] * (samples.maxlen or 0))
        rest = self._m0 - samples[0]
        samples.append(value)
        self._count -= 1
        if self._count <= 0:
            self._resum()
        else:
            last = self._last
            self._m2 += rest - 2.0 * self._m1 + last * last * value
            self._m1 += last * value - rest
            self._m0 = rest + value
        m0, m1, m2 = self._m0, self._m1, self._m2
        a, b = self._level, self._slope
        self.level = a[0] * m0 + a[1] * m1 + a[2] * m2
        self.slope = b[0] * m0 + b[1] * m1 + b[2] * m2
        return self.slope

    def _resum(self) -> None:
        """The moments summed from the window itself."""
        samples = self._samples
        self._m0 = math.fsum(samples)
        self._m1 = math.fsum(j * x for j, x in enumerate(samples))
        self._m2 = math.fsum(j * j * x for j, x in enumerate(samples))
        self._count = self.RESUM_SAMPLES
