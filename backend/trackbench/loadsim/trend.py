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
import operator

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


class Trend:
    """The running slope of one signal: `update` with each period's sample."""

    __slots__ = ("_level", "_samples", "_slope", "level", "slope")

    def __init__(self, samples: int, period_s: float) -> None:
        self._level, self._slope = fit_weights(samples, period_s)
        self._samples: collections.deque[float] = collections.deque(maxlen=samples)
        self.level = self.slope = 0.0

    def update(self, value: float) -> float:
        """The slope with `value` the newest sample; 0 until the window is full (a signal seen
        for the first time is taken as having held its first value)."""
        samples = self._samples
        if not samples:
            samples.extend([value] * (samples.maxlen or 0))
        samples.append(value)
        self.level = sum(map(operator.mul, self._level, samples))
        self.slope = sum(map(operator.mul, self._slope, samples))
        return self.slope
