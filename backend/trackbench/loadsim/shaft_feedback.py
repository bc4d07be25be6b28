"""The hard axle's shaft feedback: state feedback placed on the filter's model, motors included.

The differential mode's error e = (φ − φ_r, ω_d − ω_r, Δ_m − Δ_m,r, q_1 − q_1,r … q_n − q_n,r)
obeys the shaft filter's model (`shaft_observer.ObserverModel`: the mode, the motors' lag τ_m and
their n periods of delay), e[k+1] = A·e[k] + B·v[k], with v the command's deviation from the
feed-forward (`shaft_reference`). The feedback v = −K·e is placed by Ackermann's formula
(single input, K = [0 … 0 1]·𝒞⁻¹·p(A), 𝒞 the controllability matrix, p the wanted
characteristic polynomial): the mode at ω_cl with ζ_cl, the motors' lag and delay where they
are (e^(−Ts/τ_m), n × 0).

Why the motors are in it (issue 14): gains for the mode alone (K_φ = J_red·ω_cl² − k,
K_ω = 2·ζ_cl·ω_cl·J_red − c) ignore the 1 ms delay and 2 ms lag the feedback acts through. On the
exact discrete plant with them, those gains left a second pair at 220–280 rad/s damped down to
ζ 0.52 over shafts k ×0.5…×2, ζ 0.1…0.5 (0.41 fitted from a step), and 0.40 at 3 ms of lag.
Placed with the motors, every pole of the same loops has ζ ≥ 0.99, and ≥ 0.86 at 3 ms of lag
(tests/loadsim/test_shaft_feedback.py; docs/load-simulation.md).
"""

from __future__ import annotations

import cmath
import functools
import math

import numpy as np

from trackbench.loadsim.shaft_observer import ObserverModel


def mode_states(model: ObserverModel) -> int:
    """φ, ω_d, Δ_m, q_1…q_n: the filter's states but the disturbance (not controllable)."""
    return model.states - 1


def wanted_poles(model: ObserverModel, loop_rad_s: float, damping: float) -> list[complex]:
    """The closed loop's discrete poles: the mode's pair at ω_cl, ζ_cl (s = −ζω ± ω·√(ζ² − 1)),
    the motors' lag pole e^(−Ts/τ_m) and their delay's n at 0, each z = e^(s·Ts)."""
    h = model.period_s
    root = cmath.sqrt(damping * damping - 1.0)
    pair = [cmath.exp((-damping + sign * root) * loop_rad_s * h) for sign in (1.0, -1.0)]
    return [*pair, complex(math.exp(-h / model.motor_lag_s))] + [0j] * model.delay_periods


@functools.cache
def shaft_gains(model: ObserverModel, loop_rad_s: float, damping: float) -> tuple[float, ...]:
    """K = (K_φ, K_ω, K_m, K_q1 … K_qn) placing `wanted_poles` (Ackermann); cached per model,
    as the filter's gain, so that no control period pays for it."""
    size = mode_states(model)
    a, b, _, _ = model.matrices()
    a, b = a[:size, :size], b[:size]
    reach = np.column_stack([np.linalg.matrix_power(a, i) @ b for i in range(size)])
    coefficients = np.real(np.poly(wanted_poles(model, loop_rad_s, damping)))
    poly = sum(c * np.linalg.matrix_power(a, size - i) for i, c in enumerate(coefficients))
    last = np.zeros(size)
    last[-1] = 1.0
    k = np.linalg.solve(reach.T, last) @ poly  # [0 … 0 1]·𝒞⁻¹·p(A)
    return tuple(float(g) for g in k)
