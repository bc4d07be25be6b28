"""Equivalent inertia of a run, as the brake feels it: least squares on the integrated balance.

    J·(ω(t_k) − ω(t_0)) = ∫_{t_0}^{t_k} T_net dt     for every sample k,

T_net the net accelerating torque on the spindle (the measured test torque plus the resistances
the target adds), so J = Σ Δω_k·I_k / Σ Δω_k². The integral form needs no differentiation of a
noisy speed.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import cumulative_trapezoid

from trackbench.arrays import Array
from trackbench.physics.validation import ParameterError


def equivalent_inertia(t_s: Array, speed_rad_s: Array, net_torque_nm: Array) -> float:
    """J (kg·m²) that best explains the speed change by the net torque over the series."""
    t, w, torque = (np.asarray(x, dtype=np.float64) for x in (t_s, speed_rad_s, net_torque_nm))
    if not (t.shape == w.shape == torque.shape and t.ndim == 1 and t.size >= 3):
        raise ParameterError("series", "three aligned 1-D series of at least 3 samples", t.shape)
    impulse = cumulative_trapezoid(torque, t, initial=0)
    dw = w - w[0]
    denominator = float(np.dot(dw, dw))
    if denominator == 0.0:
        raise ParameterError("speed_rad_s", "a series whose speed changes", "a constant speed")
    return float(np.dot(dw, impulse)) / denominator
