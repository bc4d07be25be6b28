"""The hard axle's reference: the shaft filter's own discrete model inverted (issue 14).

The differential mode in the filter's discretisation (`shaft_observer`; the plant's), with
T_s = k·φ + c·ω_d the shaft torque, Δ_m the motors' acting differential torque, n periods of
delay and w, d the brakes' differential and the disturbance:

    ω_d[m+1] = ω_d[m] + Ts/J_red·(Δ_m[m] + w[m] + d − T_s[m]),   φ[m+1] = φ[m] + Ts·ω_d[m+1]
    Δ_m[m+1] = a·Δ_m[m] + (1 − a)·Δ[m − n],   a = e^(−Ts/τ_m)

A command Δ[k] first moves T_s at k + n + 2. The reference is the trajectory of this model
whose shaft torque is the target y (T_d/i_r predicted 1 … n + 2 periods on): from the committed
(φ_r, ω_r) at k,

    ω_r[m+1] = (y[m+1] − k·φ_r[m]) / (c + k·Ts)           (so that k·φ_r + c·ω_r = y at m + 1)
    Δ_m,r[m] = y[m] + J_red·(ω_r[m+1] − ω_r[m])/Ts − ŵ[m] − d̂
    Δ_ff[k]  = (Δ_m,r[k+n+1] − a·Δ_m,ff[k+n]) / (1 − a)

with Δ_m,ff[k+n] what the earlier feed-forward commands already fix. On the model this is exact:
its shaft torque equals the targets n + 2 periods after they were predicted (tests). Because
(φ_r, ω_r) and the feed-forward in flight are a trajectory of the same model the filter runs,
the feedback's error x̂ − x_r obeys e[k+1] = (A − B·K)·e (`shaft_feedback`) instead of chasing a
reference that runs ahead of what the motors can have done.

Why not the continuous inverse it replaced (D_r = r + τ_m·ṙ + J_red·φ̈_r with r one period on,
φ_r from k·φ_r + c·φ̇_r = r): its twist rate φ̇_r belonged to the next period while the
filter's ω̂_d belongs to this one, so the feedback read an error of Ts·φ̈_r at every change of
the brakes' rate (≈ 65 N·m of command at the onset of a 12 N·m/ms ramp on a k ×0.5 shaft), and
J_red·φ̈_r passed through the motors' lag uninverted. Noise-free on the two-spindle plant, a
saturation onset into a 10 N·m/ms ramp ran 15–20 N·m ahead of T_d for 30–60 ms; with this
reference 5–9 N·m (the rest: the brakes' trend, extrapolated n + 2 periods, overshoots a rise
that slows).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from trackbench.loadsim.shaft_observer import ObserverModel


class ShaftReference:
    """The reference trajectory and the feed-forward that drives the model along it."""

    __slots__ = (
        "_a",
        "_acting",
        "_c",
        "_h",
        "_j",
        "_k",
        "_queued",
        "twist_rad",
        "twist_rate_rad_s",
    )

    def __init__(self, model: ObserverModel) -> None:
        self._h, self._j = model.period_s, model.reduced_inertia_kgm2
        self._k, self._c = model.stiffness_nm_rad, model.damping_nm_s
        self._a = math.exp(-model.period_s / model.motor_lag_s)
        self._acting = 0.0  # the feed-forward's Δ_m,ff[k]
        self._queued = [0.0] * model.delay_periods  # its commands on their way, oldest first
        self.twist_rad = self.twist_rate_rad_s = 0.0  # φ_r[k], ω_r[k]: an untwisted shaft

    def step(self, targets_nm: Sequence[float], brakes_nm: float, disturbance_nm: float) -> float:
        """Δ_ff[k] (N·m) for `targets_nm` = y[k+1 … k+n+2], `brakes_nm` = ŵ[k+n+1] (the brakes'
        differential where the command acts) and d̂; the reference then advances to k + 1."""
        h, k, a = self._h, self._k, self._a
        stiff = self._c + k * h
        rate = (targets_nm[0] - k * self.twist_rad) / stiff  # ω_r[k+1]
        twist = self.twist_rad + h * rate
        self.twist_rad, self.twist_rate_rad_s = twist, rate
        previous = rate
        for y in targets_nm[1:]:  # on to ω_r[k+n+1], ω_r[k+n+2]
            previous, rate = rate, (y - k * twist) / stiff
            twist += h * rate
        acceleration = self._j * (rate - previous) / h
        wanted = targets_nm[-2] + acceleration - brakes_nm - disturbance_nm
        fixed = self._acting
        for queued in self._queued:  # Δ_m,ff[k+1 … k+n]
            fixed = a * fixed + (1.0 - a) * queued
        forward = (wanted - a * fixed) / (1.0 - a)
        self._acting = a * self._acting + (1.0 - a) * self._queued[0]
        self._queued = [*self._queued[1:], forward]
        return forward
