"""The hard axle's differential mode, estimated: a steady-state Kalman filter (issue 14).

The shaft controller of `axle_loop.AxleLoop` damped the shaft on the measured speed difference
ω_L − ω_R. The speed sensors' noise (0.1 rpm RMS each, physics.md §5) times its damping gain
(≈ 8 kN·m·s/rad) put ≈ 125 N·m RMS on each motor command and 12 N·m RMS on the chamber torque.
This filter fuses the chamber torque meter (5 N·m RMS) with the speed difference through the
mode's own model, per period Ts (the plant's discretisation: loadsim.plant, loadsim.axle):

    ω_d[k+1] = ω_d[k] + Ts/J_red·(w[k] + Δ_m[k] + d[k] − k_s·φ[k] − c·ω_d[k])
    φ[k+1]   = φ[k] + Ts·ω_d[k+1]
    Δ_m[k+1] = a·Δ_m[k] + (1 − a)·q_1[k],   a = exp(−Ts/τ_m)    (the motors' lag)
    q_i[k+1] = q_{i+1}[k],  q_n[k+1] = Δ[k]                      (n periods of delay)
    d[k+1]   = d[k] + (a random walk)
    y[k]     = (k_s·φ[k] + c·ω_d[k] + meter noise,  ω_d[k] + the two speed sensors' noise)

with φ the twist, ω_d = ω_L − ω_R, Δ = (u_L − u_R)/2 the motors' differential command, Δ_m what
acts of it, w = (T_L − T_R)/2 the brakes' differential torque (measured: its meters' noise is
process noise), d what the model does not know (the spindles' friction difference, unequal
flywheels, and a shaft stiffer or softer than its model: the filter takes it out as a
disturbance). The delay n is what the loop sees from a command to the drive: one period on
the plant, two against the twin in lockstep, where period k reads the answer to command k − 1
(measured by the link, not fitted: worker/spin_up.py; the lag τ_m is identified at spin-up,
`shaft_identification.fit_drive_lag`). `gain` solves the discrete Riccati equation once;
`predict` and `correct` are scalar arithmetic (a 5-state filter in numpy would cost ~20 µs a
period, this ~4 µs).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from trackbench.physics.validation import ParameterError, positive

# assumption: the disturbance's random walk per period (N·m). Larger follows a model error
# sooner, smaller keeps more of the meters' noise out. Measured with the loop's model (its
# model-error noise of 500 N·m, axle_loop.MODEL_TORQUE_NM), open loop on the noisy two-spindle
# plant: d̂ carries 0.5 N·m RMS of noise and reaches 63 % of an unknown 50 N·m friction step on
# one spindle in 0.25 s (the servo's own feedback holds the shaft meanwhile)
DISTURBANCE_WALK_NM = 2.0


@dataclass(frozen=True, slots=True)
class ObserverModel:
    """The differential mode the filter assumes (SI), and the noise it weighs."""

    reduced_inertia_kgm2: float  # J_red = J_L·J_R/(J_L + J_R)
    stiffness_nm_rad: float  # k_s of the bench's configured (or identified) shaft
    damping_nm_s: float  # c
    motor_lag_s: float  # τ_m behind the delay
    period_s: float
    meter_noise_nm: float  # the chamber torque meter, RMS
    speed_noise_rad_s: float  # one speed sensor, RMS (the difference has √2 of it)
    brake_noise_nm: float  # one brake torque meter, RMS (w = (T_L − T_R)/2 has 1/√2 of it)
    disturbance_walk_nm: float = DISTURBANCE_WALK_NM
    model_torque_nm: float = 0.0  # the model's own error as a torque on the mode, RMS
    delay_periods: int = 1  # n: a command reaches the motors' lag n periods after it is sent

    def __post_init__(self) -> None:
        for name in ("reduced_inertia_kgm2", "stiffness_nm_rad", "motor_lag_s", "period_s"):
            positive(name, getattr(self, name))
        if not (isinstance(self.delay_periods, int) and self.delay_periods >= 1):
            raise ParameterError(
                "delay_periods", "a whole number of periods ≥ 1", self.delay_periods
            )

    @property
    def states(self) -> int:
        """φ, ω_d, Δ_m, q_1…q_n, d."""
        return 4 + self.delay_periods

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, G, C) of x[k+1] = A·x + B·Δ + G·w, y = C·x; x = (φ, ω_d, Δ_m, q_1…q_n, d) as
        in the module docstring."""
        h, j, size = self.period_s, self.reduced_inertia_kgm2, self.states
        k, c = self.stiffness_nm_rad, self.damping_nm_s
        a = math.exp(-h / self.motor_lag_s)
        rate = np.zeros(size)  # ω_d[k+1]
        rate[:3], rate[-1] = (-h * k / j, 1.0 - h * c / j, h / j), h / j
        A = np.zeros((size, size))
        A[1] = rate
        A[0] = h * rate
        A[0, 0] += 1.0  # φ[k+1] = φ + Ts·ω_d[k+1]
        A[2, 2], A[2, 3] = a, 1.0 - a
        for i in range(3, size - 2):
            A[i, i + 1] = 1.0  # q_i[k+1] = q_{i+1}[k]
        A[-1, -1] = 1.0
        B = np.zeros(size)
        B[size - 2] = 1.0  # q_n[k+1] = Δ[k]
        G = np.zeros(size)
        G[:2] = h * h / j, h / j
        C = np.zeros((2, size))
        C[0, :2], C[1, 1] = (k, c), 1.0
        return A, B, G, C

    def gain(self) -> np.ndarray:
        """The steady-state Kalman gain L (5 × 2) of the current-estimate form (a Riccati
        solve of several ms: `steady_gain` keeps each model's)."""
        A, _, G, C = self.matrices()
        torque = math.hypot(self.brake_noise_nm / math.sqrt(2.0), self.model_torque_nm)
        Q = np.outer(G, G) * torque**2
        Q[-1, -1] += self.disturbance_walk_nm**2
        Q += np.eye(self.states) * 1e-12  # keeps the Riccati solve regular for the delay states
        R = np.diag([self.meter_noise_nm**2, 2.0 * self.speed_noise_rad_s**2])
        P = linalg.solve_discrete_are(A.T, C.T, Q, R)
        return np.asarray(P @ C.T @ np.linalg.inv(C @ P @ C.T + R))


@functools.cache
def steady_gain(model: ObserverModel) -> tuple[tuple[float, float], ...]:
    """`model.gain()` as rows of floats, solved once per model: a run's stops share one, and
    the solve must not fall into a control period (`axle_loop.prepare_axle`)."""
    return tuple((float(row[0]), float(row[1])) for row in model.gain())


class ShaftObserver:
    """The running filter: `correct` with the period's measurements, then `predict` with the
    command sent and the brakes' differential torque."""

    __slots__ = ("_a", "_c", "_gain", "_h", "_j", "_k", "_x")

    def __init__(self, model: ObserverModel) -> None:
        self._gain = steady_gain(model)
        self._h, self._j = model.period_s, model.reduced_inertia_kgm2
        self._k, self._c = model.stiffness_nm_rad, model.damping_nm_s
        self._a = math.exp(-model.period_s / model.motor_lag_s)
        self._x = [0.0] * model.states

    @property
    def twist_rad(self) -> float:
        return self._x[0]

    @property
    def twist_rate_rad_s(self) -> float:
        return self._x[1]

    @property
    def shaft_torque_nm(self) -> float:
        """T̂_s = k_s·φ̂ + c·ω̂_d."""
        return self._k * self._x[0] + self._c * self._x[1]

    @property
    def disturbance_nm(self) -> float:
        return self._x[-1]

    def correct(self, chamber_torque_nm: float, speed_difference_rad_s: float) -> None:
        """x̂ += L·(y − C·x̂): the period's chamber torque and ω_L − ω_R."""
        x = self._x
        e_torque = chamber_torque_nm - (self._k * x[0] + self._c * x[1])
        e_speed = speed_difference_rad_s - x[1]
        for i, (l_torque, l_speed) in enumerate(self._gain):
            x[i] += l_torque * e_torque + l_speed * e_speed

    def predict(self, command_nm: float, brakes_nm: float) -> None:
        """x̂ ← A·x̂ + B·Δ + G·w: Δ the differential command sent, w = (T_L − T_R)/2."""
        x = self._x
        phi, rate, motor, dist = x[0], x[1], x[2], x[-1]
        h, j = self._h, self._j
        rate += h / j * (brakes_nm + motor + dist - self._k * phi - self._c * rate)
        phi += h * rate
        motor = self._a * motor + (1.0 - self._a) * x[3]
        self._x = [phi, rate, motor, *x[4:-1], command_nm, dist]

    def reset(self, twist_rad: float, twist_rate_rad_s: float) -> None:
        """Start from a known twist and rate (a shaft at rest, untwisted: zeros)."""
        self._x = [twist_rad, twist_rate_rad_s] + [0.0] * (len(self._x) - 2)
