"""The modes of a sampled response: its damped exponentials, by the matrix pencil method.

A linear system's free response is a sum of damped exponentials, y[n] = Σ a_i·z_i^n, one per
pole z_i = e^(s_i·Ts). The matrix pencil method (Hua & Sarkar, IEEE Trans. ASSP 38(5), 1990)
finds the z_i without a model: the Hankel matrix Y[i, j] = y[i + j] has rank M, the number of
modes; its first M right singular vectors V span the poles' Vandermonde vectors, and shifting
V by one sample multiplies them by the poles, V[1:] = V[:-1]·Φ, so z = eig(Φ); the a_i then
follow by least squares. Each mode's natural frequency is |s| and its damping ratio −Re(s)/|s|.

Why (issue 14): the damping of the shaft's closed loop is that of its poles. A second-order
formula from a step's overshoot reads the feed-forward's lead as ringing: the loop whose fitted
poles all have ζ ≥ 0.99 overshoots a step in T_d by 12–40 % without a second swing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trackbench.arrays import Array
from trackbench.physics.validation import ParameterError

# assumption: singular values below this fraction of the largest are noise, not modes; for
# simulated responses (round-off ~1e-16 of the signal), well above round-off, well below a mode
RANK_TOLERANCE = 1e-6
# assumption: a mode carrying less than this fraction of the response's largest value cannot
# ring visibly (and the pencil's near-zero singular directions give such modes)
SIGNIFICANT = 0.01


@dataclass(frozen=True, slots=True)
class Mode:
    """One damped exponential of a response (a complex pair counted once)."""

    natural_rad_s: float  # |s|
    damping_ratio: float  # −Re(s)/|s|: 1 for a real pole, below 1 for an oscillating pair
    amplitude: float  # |a|, the mode's share of the response at its first sample (×2 a pair)


def modes(response: Array, period_s: float, tolerance: float = RANK_TOLERANCE) -> list[Mode]:
    """The damped exponentials of `response` (sampled every `period_s`), from its first sample."""
    y = np.asarray(response, dtype=float)
    if y.size < 8 or not np.all(np.isfinite(y)):
        raise ParameterError("response", "at least 8 finite samples", f"{y.size} samples")
    width = y.size // 2  # the pencil parameter: n/3…n/2 is least sensitive to noise (Hua)
    hankel = np.lib.stride_tricks.sliding_window_view(y, width + 1)
    _, singular, vh = np.linalg.svd(hankel, full_matrices=False)
    rank = int(np.sum(singular > tolerance * singular[0]))
    v = vh[:rank].T
    shift = np.linalg.lstsq(v[:-1], v[1:], rcond=None)[0]
    poles = np.linalg.eigvals(shift).astype(complex)  # all real: eigvals gives floats
    vandermonde = poles[np.newaxis, :] ** np.arange(y.size)[:, np.newaxis]
    amplitudes = np.linalg.lstsq(vandermonde, y.astype(complex), rcond=None)[0]
    found = []
    for z, a in zip(poles, amplitudes, strict=True):
        if z.imag < 0.0 or abs(z) < 1e-12:
            continue  # a pair counted at its upper half; a pole at 0 is a delay, not a mode
        s = np.log(z) / period_s
        paired = 2.0 if z.imag > 0.0 else 1.0
        found.append(Mode(float(abs(s)), float(-s.real / abs(s)), paired * float(abs(a))))
    return sorted(found, key=lambda m: m.damping_ratio)


def least_damped(
    response: Array, period_s: float, tolerance: float = RANK_TOLERANCE
) -> Mode | None:
    """The least damped mode carrying at least SIGNIFICANT of the response's peak and lasting
    longer than a period (faster ones, |z| < 1/e, are how the fit draws a delay's kink); None:
    the response is zero, or no mode is left."""
    peak = float(np.max(np.abs(response)))
    if peak == 0.0 or not math.isfinite(peak):
        return None
    ringing = [
        m
        for m in modes(response, period_s, tolerance)
        if m.amplitude >= SIGNIFICANT * peak
        and m.damping_ratio * m.natural_rad_s * period_s < 1.0  # one period's transient: a delay
    ]
    return ringing[0] if ringing else None
