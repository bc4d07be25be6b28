"""The paper's four load-simulation controllers (Section 4.2, Figs. 19–21) behind one interface.

Every controller is called once per period with ω_em and dω_em/dt of the target, the measured
spindle speed ω and the measured test torque T, and returns the motor command u (N·m), limited
as the drive limits it (the PI's state is held back when the limit bites: anti-windup).

- (a) forward speed tracking:     u = C·(ω_em − ω)
- (b) + torque feedforward:       u = C·(ω_em − ω) − T
- (c) + compensation module:      u = C·(C_comp·ω_em − ω) − T,  C_comp = 1 + 1/(G·C), G = 1/(J·s),
      realised as ω_em + C⁻¹·F·(J·s·ω_em) with s the backward difference and F = 1/(τ_f·s + 1)
- (d) + compensator: the bench model Ĝ (inertia, friction, lag, delay, limits) runs alongside.
      Its command inverts the model: the torque T_req = J·(dω_em/dt + K_d·(ω_em − ω̂)) − T − M̂0
      (the mixed-inertia balance) through the model's lag, u_ff = (T_req − a·T̂_m[k+1])/(1 − a);
      the PI sees only the model mismatch ω̂ − ω: u = u_ff + C·(ω̂ − ω).

C is a Tustin PI: u[k] = u[k−1] + (Kp + Ki·Ts/2)·e[k] − (Kp − Ki·Ts/2)·e[k−1].
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Literal, Protocol

from trackbench.loadsim.inertia import balance_torque
from trackbench.loadsim.plant import BenchPlant, Sensors
from trackbench.loadsim.tuning import Design
from trackbench.physics.validation import ParameterError

Variant = Literal["a", "b", "c", "d"]
VARIANTS: tuple[Variant, ...] = ("a", "b", "c", "d")


class Controller(Protocol):
    """One period of a load-simulation controller; returns the motor command (N·m)."""

    def step(
        self,
        vehicle_speed: float,
        vehicle_acceleration: float,
        bench_speed: float,
        test_torque: float,
    ) -> float: ...


class TustinPI:
    """Discrete PI, Tustin: C(z) = (b0 + b1·z⁻¹)/(1 − z⁻¹).

    b0 = Kp + Ki·Ts/2, b1 = −(Kp − Ki·Ts/2).
    """

    __slots__ = ("_last_error", "b0", "b1", "output")

    def __init__(self, kp: float, ki: float, period_s: float) -> None:
        self.b0 = kp + 0.5 * ki * period_s
        self.b1 = -(kp - 0.5 * ki * period_s)
        self.output = 0.0
        self._last_error = 0.0

    def step(self, error: float) -> float:
        """u[k] = u[k−1] + b0·e[k] + b1·e[k−1]."""
        self.output += self.b0 * error + self.b1 * self._last_error
        self._last_error = error
        return self.output


class _Tracking:
    """Shared by (a)–(c): feedforward + PI on a speed error, limited, with anti-windup."""

    __slots__ = ("_limit", "pi")

    def __init__(self, design: Design) -> None:
        self.pi = TustinPI(design.kp, design.ki, design.bench.period_s)
        self._limit: Callable[[float, float], float] = design.bench.motor.limit

    def _command(self, feedforward: float, error: float, bench_speed: float) -> float:
        wanted = feedforward + self.pi.step(error)
        command = self._limit(wanted, bench_speed)
        if command != wanted:  # hold the PI at what the drive accepts
            self.pi.output += command - wanted
        return command


class ForwardTracking(_Tracking):
    """(a) Fig. 19: u = C·(ω_em − ω)."""

    __slots__ = ()

    def step(
        self,
        vehicle_speed: float,
        vehicle_acceleration: float,
        bench_speed: float,
        test_torque: float,
    ) -> float:
        return self._command(0.0, vehicle_speed - bench_speed, bench_speed)


class TorqueFeedforward(_Tracking):
    """(b) Fig. 20 step 1: u = C·(ω_em − ω) − T, ω/T = G_em·G·C/(1 + G·C) for an ideal motor."""

    __slots__ = ()

    def step(
        self,
        vehicle_speed: float,
        vehicle_acceleration: float,
        bench_speed: float,
        test_torque: float,
    ) -> float:
        return self._command(-test_torque, vehicle_speed - bench_speed, bench_speed)


class CompensationModule(_Tracking):
    """(c) Fig. 20 step 2: the reference pre-filtered by C_comp = 1 + 1/(G·C), then as (b).

    1/(G·C)·ω_em = C⁻¹·(J·s·ω_em) is improper for an inertia G; realised with the backward
    difference for s, the filter F = 1/(τ_f·s + 1) (exact for a held input) and C⁻¹ run as its
    own stable recursion: b0·q[k] + b1·q[k−1] = x[k] − x[k−1] (|b1/b0| < 1).
    """

    __slots__ = ("_beta", "_inertia", "_last_filtered", "_last_ref", "_period", "_q", "_x")

    def __init__(self, design: Design, speed_rad_s: float) -> None:
        super().__init__(design)
        self._inertia = design.inertia_kgm2
        self._period = design.bench.period_s
        self._beta = 1.0 - math.exp(-design.bench.period_s / design.filter_s)
        self._last_ref = speed_rad_s
        self._x = self._last_filtered = self._q = 0.0

    def step(
        self,
        vehicle_speed: float,
        vehicle_acceleration: float,
        bench_speed: float,
        test_torque: float,
    ) -> float:
        torque = self._inertia * (vehicle_speed - self._last_ref) / self._period  # J·s·ω_em
        self._last_ref = vehicle_speed
        self._x += self._beta * (torque - self._x)  # F
        pi = self.pi
        self._q = (self._x - self._last_filtered - pi.b1 * self._q) / pi.b0  # C⁻¹
        self._last_filtered = self._x
        return self._command(-test_torque, vehicle_speed + self._q - bench_speed, bench_speed)


class ModelCompensator(_Tracking):
    """(d) Fig. 21: the bench model runs alongside; the PI corrects only the model mismatch."""

    __slots__ = ("_friction", "_gain", "_inertia", "model")

    def __init__(self, design: Design, speed_rad_s: float) -> None:
        super().__init__(design)
        ideal = replace(design.bench, sensors=Sensors.ideal())
        self.model = BenchPlant(ideal, design.inertia_kgm2, speed_rad_s)
        self._friction = design.bench.friction.torque
        self._inertia = design.inertia_kgm2
        self._gain = design.model_gain_per_s

    def step(
        self,
        vehicle_speed: float,
        vehicle_acceleration: float,
        bench_speed: float,
        test_torque: float,
    ) -> float:
        model = self.model
        predicted = model.speed
        accel = vehicle_acceleration + self._gain * (vehicle_speed - predicted)
        required = balance_torque(self._inertia, accel, test_torque, self._friction(predicted))
        a = model.lag_decay
        feedforward = (required - a * model.next_motor_torque) / (1.0 - a)  # the model limits it
        model.step(feedforward, test_torque)
        return self._command(feedforward, predicted - bench_speed, bench_speed)


def make_controller(variant: Variant, design: Design, speed_rad_s: float) -> Controller:
    """The controller of one variant, starting at the target's speed."""
    if variant == "a":
        return ForwardTracking(design)
    if variant == "b":
        return TorqueFeedforward(design)
    if variant == "c":
        return CompensationModule(design, speed_rad_s)
    if variant == "d":
        return ModelCompensator(design, speed_rad_s)
    raise ParameterError("variant", f"one of {', '.join(VARIANTS)}", variant)
