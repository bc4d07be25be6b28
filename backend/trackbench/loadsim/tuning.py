"""Controller design: the documented tuning rules, from the bench model alone.

- Speed PI, symmetric optimum (Kessler) for the plant 1/(J·s) in series with the small time
  constants of the loop lumped into T_Σ = τ_m + Ts + Ts/2 (motor lag, one-period transport delay,
  zero-order hold): Kp = J/(a·T_Σ), Ti = a²·T_Σ, Ki = Kp/Ti, with a = 3 rather than Kessler's
  a = 2: lumping the delay into T_Σ is optimistic for the discrete loop, where a = 2 leaves 30°
  of phase margin and a = 3 leaves 49° at a crossover of 98 rad/s (`frequency.speed_loop_margins`
  at the defaults; they depend on τ_m and Ts, not on J).
- Model correction of variant (d): a proportional gain K_d (1/s) on the noise-free model's speed
  error. That loop is an integrator behind a dead time of 2.5·Ts (two periods of command latency
  and the hold); phase margin 60° sets K_d = (π/6)/(2.5·Ts).
- Compensation filter of variant (c): one period, τ_f = Ts, the fastest pole a 1 kHz loop holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from trackbench.loadsim.plant import Bench
from trackbench.physics.validation import positive

SYMMETRIC_OPTIMUM_SPREAD = 3.0  # the a above; Kessler's classic value is 2 (see the docstring)
MODEL_LATENCY_PERIODS = 2.5  # variant (d): command → model torque (2 periods) + hold (½)


@dataclass(frozen=True, slots=True)
class Design:
    """What the controllers know: the bench model (nominal), the engaged inertia, the gains."""

    bench: Bench
    inertia_kgm2: float  # J = J0 + engaged flywheels, nominal
    kp: float  # N·m per rad/s
    ki: float  # N·m per rad
    model_gain_per_s: float  # K_d, variant (d)
    filter_s: float  # τ_f, variant (c)

    def __post_init__(self) -> None:
        for name in ("inertia_kgm2", "kp", "ki", "model_gain_per_s", "filter_s"):
            positive(name, getattr(self, name))


def small_time_constant(bench: Bench) -> float:
    """T_Σ = τ_m + Ts + Ts/2 (s): motor lag, transport delay, zero-order hold."""
    return bench.motor.lag_s + 1.5 * bench.period_s


def symmetric_optimum(
    inertia_kgm2: float, small_time_constant_s: float, spread: float = SYMMETRIC_OPTIMUM_SPREAD
) -> tuple[float, float]:
    """(Kp, Ki) = (J/(a·T_Σ), Kp/(a²·T_Σ)) for the plant 1/(J·s·(T_Σ·s + 1))."""
    positive("spread", spread)
    kp = inertia_kgm2 / (spread * small_time_constant_s)
    return kp, kp / (spread * spread * small_time_constant_s)


def design(bench: Bench, inertia_kgm2: float) -> Design:
    """Gains for a bench with this engaged inertia, by the rules above."""
    positive("inertia_kgm2", inertia_kgm2)
    kp, ki = symmetric_optimum(inertia_kgm2, small_time_constant(bench))
    return Design(
        bench=bench,
        inertia_kgm2=inertia_kgm2,
        kp=kp,
        ki=ki,
        model_gain_per_s=(math.pi / 6.0) / (MODEL_LATENCY_PERIODS * bench.period_s),
        filter_s=bench.period_s,
    )
