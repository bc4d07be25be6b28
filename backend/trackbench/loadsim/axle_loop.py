"""The hard-axle bench's loop body `AxleLoop`, following the coupled vehicle (coupled_vehicle.py),
with what it is designed from: the shaft model, the differential mode's placement, the shaft
filter's model. A module of its own (issue 16) because its design and measured assumptions are
most of it; the `Pair` interface, the independent sides' body and `make_pair` are pairs.py's.

**Controller `AxleLoop`** (hard-axle bench). Common mode: one of the four variants, designed for
the summed bench (J_L + J_R, both frictions, both motors), makes the mean spindle speed
(ω_L + ω_R)/2 follow ω_em from the summed measured torque T_L + T_R; it returns the summed
command u. Differential mode: with u_L = u/2 + Δ, u_R = u/2 − Δ and equal inertias J the two
spindle balances give, for the twist φ and the shaft torque T_s = k·φ + c·φ̇,

    J_red·φ̈ = D − T_s,   D = (b_R − b_L)/2 + Δ + (M0_L − M0_R)/2,   J_red = J/2

(a rigid shaft would carry T_s = D; the real one is a ~10 Hz mode with ζ = 0.3 behind the
motors' 3.5 ms, and its ringing and lag were the chamber error). Per period, with r the model's
T_d/i_r one period ahead:

1. Prediction: each brake's trend ḃ (its backward difference through a 3 ms first-order
   filter) gives b̂ = b + H·ḃ, and r = T_d/i_r of min(b̂_i, T_φi) (`Turning`, so the kink at
   the onset of saturation is predicted as well), H = Ts; ṙ from r at H + Ts.
2. Shaft inversion: the reference twist φ_r with k·φ_r + c·φ̇_r = r (φ̇_r = (r − k·φ_r)/c) is
   the twist that carries r exactly; its differential torque is D_r = r + τ_m·ṙ +
   J_red·φ̈_r = r + τ_m·ṙ + (J_red/c)·(ṙ − k·φ̇_r), τ_m·ṙ inverting the motors' lag.
3. The shaft's state estimated (`shaft_observer`, issue 14): a steady-state Kalman filter of
   the mode fuses the chamber torque meter with ω_L − ω_R and gives φ̂, φ̂̇ and d̂, a
   disturbance torque (the friction difference, unequal flywheels, a shaft unlike its model).
   On the raw speed difference the damping put the speed sensors' noise on the motors: the
   chamber torque read 12 N·m RMS from T_d at every pressure; on the estimate 0.7 N·m at 1 MPa.
4. D = D_r − K·(x̂ − x_r) on the error of the twist, its rate and the feedback's own part of the
   motors' torque acting and on its way, K placed through the motors' delay and lag
   (`shaft_feedback`) with the error's mode at ω_cl = 1.5·ω_n, ζ_cl = 1.6, and
   Δ = D − ŵ − d̂: the disturbance is taken out as the filter sees it, and the brakes'
   w = (b_R − b_L)/2 where the command will act, ŵ = w + (H + τ_m)·ẇ (through the same delay
   and lag as D_r; cancelling the present w drove the shaft with (H + τ_m)·ẇ too much on
   every ramp: a 7.5 N·m/ms ramp of T_d overshot by 30 %, then 24 %, a step 66 %, then 52 %).

k and ζ are the shaft identified at the run's first spin-up (`shaft_identification`: a
differential multisine, k and c fitted from the chamber meter and ω_L − ω_R), or the bench's
configured one (`SHAFT_MODEL`, the datasheet's) when the fit is refused; c = 2·ζ·sqrt(k·J_red);
the filter is told the differential command that was actually sent. Speed has priority over the
chamber torque: when a side's drive limits its command, Δ is cut so that u_L + u_R = u still
holds where the other side can take it.
"""

from __future__ import annotations

import math
from dataclasses import replace

from trackbench.loadsim.axle import Axle
from trackbench.loadsim.controllers import Controller, Variant, make_controller
from trackbench.loadsim.coupled_vehicle import CoupledVehicle, Turning
from trackbench.loadsim.plant import Bench, Motor, engaged
from trackbench.loadsim.shaft_feedback import shaft_gains
from trackbench.loadsim.shaft_observer import ObserverModel, ShaftObserver, steady_gain
from trackbench.loadsim.tuning import design
from trackbench.physics.parameters import Road, Vehicle

# the loop's model of the shaft: the bench's configured axle (k = 200 kN·m/rad, ζ = 0.3, its
# datasheet); the twin as built differs from it (bench/truth.py: k ×0.9, ζ ×1.2)
SHAFT_MODEL = Axle()
# assumption: the differential mode's closed loop, placed through the motors (shaft_feedback) at
# ω_cl = 1.5·ω_n of the shaft model (ω_n = sqrt(k/J_red), 61 rad/s for the twin as built),
# ζ_cl = 1.6 (two real poles, 0.35 and 2.8 × ω_cl). Chosen in dry runs of the 3 MPa stop, the
# loop on the shaft identified at spin-up, 20 seeds (chamber E against the vehicle's own T_d,
# median / worst %, as built, k ×0.5, k ×2): 1.5·ω_n, ζ_cl 1.6 3.7/4.9, 5.2/6.2, 2.9/4.7;
# ζ_cl 1.0 4.4/5.5, 6.5/8.0, 3.2/5.1; ζ_cl 1.3 4.0/4.9, 5.4/6.2, 3.1/4.9; ζ_cl 2.0 3.7/4.9,
# 5.2/6.2, 2.7/4.6; 1.35·ω_n, ζ_cl 1.3 4.4/5.6, 6.1/7.7, 4.3/6.3; 1.7·ω_n, ζ_cl 1.3 / 1.6 / 2.0
# 4.4/5.4, 5.7/6.6, 1.7/3.3 / 4.3/5.4, 5.6/6.6, 1.8/3.4 / 4.1/5.3, 5.6/6.5, 2.1/3.5; 2·ω_n,
# ζ_cl 2 4.7/5.7, 6.0/6.9, 1.6/2.5 (faster loops lower the RMS and raise the E at the brake's
# onset on soft shafts). Three seeds were too few to choose by: they ranked a 1 ms trend filter
# first, which 20 seeds put last (BRAKE_TREND_FILTER_S)
SHAFT_LOOP_RATIO = 1.5
SHAFT_LOOP_DAMPING = 1.6
# assumption: what the filter allows for the shaft model's own error, as a torque on the mode
# (N·m RMS a period). In the same dry runs with the datasheet's shaft, at 100 rad/s: with 0
# every shaft damped at ζ 0.1 diverged, and k ×2 at ζ 0.3; with 500 only k ×2 at ζ 0.1. On the
# identified shaft 200 gives 6.5 / 5.5 / 3.3 %, no better than 500
MODEL_TORQUE_NM = 500.0
# assumption: T_d is predicted one period ahead, with the motors' lag inverted in D_r. Measured
# on the 3 MPa axle stop (chamber E_max): offline, the plant's motors as the model's (2 ms),
# H = 0, 1, 2 periods give 3.8 %, 8.8 %, 16.4 %; in dry runs against the twin as built (its
# motors lag 3 ms) H = 0 gives 11.3 %, H = 1 4.6 %: the hardware is slower than its model
PREDICTION_PERIODS = 1
# assumption: the brakes' trend ḃ through a first-order filter of 3 ms: long enough that the
# torque meters' 5 N·m noise adds < 2 N·m to r, short enough to follow the pressure lag.
# Shorter filters follow the brake's onset sooner and let more noise in: 3 MPa chamber E,
# median / worst of 20 seeds (as built, k ×0.5, k ×2; at ζ_cl 1.3), 3 ms 4.0/4.9, 5.4/6.2,
# 3.1/4.9 %; 2 ms 3.9/5.1, 5.6/7.1, 3.8/5.9; 1 ms 4.7/6.3, 6.3/8.4, 4.7/7.0 (3 seeds had 1 ms
# best: the worst case is the noise's). A least-squares slope over the last n samples instead
# (less noise for its lag; at ζ_cl 1.6): n = 5 3.5/4.7, 4.8/6.1, 4.1/6.0; 7 3.5/4.6, 5.0/5.9,
# 3.2/5.3; 9 4.1/5.2, 5.5/6.5, 2.6/4.6 against 3.7/4.9, 5.2/6.2, 2.9/4.7: what the soft shaft
# gains the stiff one loses, so not taken
BRAKE_TREND_FILTER_S = 0.003


def observer_model(
    bench: Bench, shaft: Axle, inertia_kgm2: float, period_s: float
) -> ObserverModel:
    """The shaft filter's model for sides of `inertia_kgm2` each, on `shaft` (as configured)."""
    reduced = 0.5 * inertia_kgm2
    k = shaft.stiffness_nm_rad
    return ObserverModel(
        reduced_inertia_kgm2=reduced,
        stiffness_nm_rad=k,
        damping_nm_s=2.0 * shaft.damping_ratio * math.sqrt(k * reduced),
        motor_lag_s=bench.motor.lag_s,
        period_s=period_s,
        meter_noise_nm=shaft.meter_noise_nm,
        speed_noise_rad_s=bench.sensors.speed_noise_rad_s,
        brake_noise_nm=bench.sensors.torque_noise_nm,
        model_torque_nm=MODEL_TORQUE_NM,
    )


def prepare_axle(
    bench: Bench, period_s: float, shaft: Axle = SHAFT_MODEL, inertia_kgm2: float | None = None
) -> None:
    """Solve the shaft filter's and feedback's gains for a run's hard axle now (1–5 ms), so
    that no brake step's first period pays for them (a real bench's clock does not wait)."""
    bench, j = engaged(bench, period_s, inertia_kgm2)
    model = observer_model(bench, shaft, j, period_s)
    steady_gain(model)
    feedback_gains(model)


def feedback_gains(model: ObserverModel) -> tuple[float, float, float, float]:
    """The shaft feedback's K: the error's mode at ω_cl = SHAFT_LOOP_RATIO·ω_n of the model's
    shaft, ζ_cl = SHAFT_LOOP_DAMPING, placed through the motors (shaft_feedback)."""
    natural = math.sqrt(model.stiffness_nm_rad / model.reduced_inertia_kgm2)
    return shaft_gains(model, SHAFT_LOOP_RATIO * natural, SHAFT_LOOP_DAMPING)


def pair_bench(bench: Bench) -> Bench:
    """Both sides of a rigid axle seen as one spindle: inertias, friction and motors doubled."""
    m = bench.motor
    return replace(
        bench,
        base_inertia_kgm2=2.0 * bench.base_inertia_kgm2,
        flywheels_kgm2=tuple(2.0 * j for j in bench.flywheels_kgm2),
        friction=bench.friction.scaled(2.0),
        motor=Motor(m.lag_s, 2.0 * m.torque_limit_nm, 2.0 * m.power_limit_w, m.speed_limit_rad_s),
    )


class AxleLoop:
    """Loop body of the hard-axle bench: common speed from the variant, shaft torque from Δ."""

    __slots__ = (
        "_ahead",
        "_ahead_s",
        "_brake_left",
        "_brake_right",
        "_damping",
        "_gains",
        "_in_flight",
        "_lag",
        "_lead_s",
        "_limit",
        "_observer",
        "_period",
        "_primed",
        "_reduced",
        "_stiffness",
        "_trend_gain",
        "_trend_left",
        "_trend_right",
        "_twist",
        "command_left",
        "command_right",
        "controller",
        "locked_left",
        "locked_right",
        "radius_m",
        "shaft",
        "target",
        "target_speed_left",
        "target_speed_right",
        "transfer_torque_nm",
    )

    def __init__(
        self,
        vehicle: Vehicle,
        road: Road,
        bench: Bench,
        variant: Variant,
        speed_rad_s: float,
        period_s: float,
        inertia_kgm2: float | None = None,
        shaft: Axle = SHAFT_MODEL,
    ) -> None:
        """`inertia_kgm2`: J0 + engaged flywheels of each side (nominal; None: all engaged);
        `shaft`: the bench's axle as configured or identified (not the twin's own)."""
        bench, j = engaged(bench, period_s, inertia_kgm2)
        self.target = CoupledVehicle(vehicle, road, speed_rad_s, period_s)
        self.controller: Controller = make_controller(
            variant, design(pair_bench(bench), 2.0 * j), speed_rad_s
        )
        self._limit = bench.motor.limit
        self._period = period_s
        self.shaft = shaft
        # the differential mode's model: J_red = J/2, the shaft's k and c (module docstring)
        self._reduced = reduced = 0.5 * j
        self._stiffness = k = shaft.stiffness_nm_rad
        self._damping = 2.0 * shaft.damping_ratio * math.sqrt(k * reduced)
        model = observer_model(bench, shaft, j, period_s)
        self._gains = feedback_gains(model)
        self._lag = math.exp(-period_s / model.motor_lag_s)
        self._in_flight = (0.0, 0.0)  # the command's deviation from D_r acting, and queued
        self._observer = ShaftObserver(model)
        self._lead_s = bench.motor.lag_s
        self._ahead = Turning(vehicle, road)  # T_d of the predicted brakes (own state)
        self._ahead_s = PREDICTION_PERIODS * period_s
        self._trend_gain = period_s / (BRAKE_TREND_FILTER_S + period_s)
        self._brake_left = self._brake_right = 0.0
        self._trend_left = self._trend_right = 0.0
        self._primed = False
        self._twist = 0.0  # φ_r, the twist that carries the reference r
        self.target_speed_left = self.target_speed_right = speed_rad_s
        self.transfer_torque_nm = 0.0
        self.radius_m = math.inf
        self.locked_left = self.locked_right = False
        self.command_left = self.command_right = 0.0

    def step(
        self,
        torque_left_nm: float,
        torque_right_nm: float,
        speed_left_rad_s: float,
        speed_right_rad_s: float,
        chamber_torque_nm: float,
    ) -> tuple[float, float]:
        """One period: ω_em[k], T_d[k] from T_L[k], T_R[k]; then (u_L, u_R) in N·m."""
        target = self.target
        speed = target.speed
        rate = target.step(torque_left_nm, torque_right_nm)
        wanted = target.turning.transfer_torque_nm
        self.target_speed_left = self.target_speed_right = speed
        self.transfer_torque_nm = wanted
        self.radius_m = target.turning.radius_m
        self.locked_left, self.locked_right = target.saturated_left, target.saturated_right
        u = self.controller.step(
            speed,
            rate,
            0.5 * (speed_left_rad_s + speed_right_rad_s),
            torque_left_nm + torque_right_nm,
        )
        # w = (b_R − b_L)/2 = (T_L − T_R)/2 with b = −T, the brakes' own differential torque
        brakes = 0.5 * (torque_left_nm - torque_right_nm)
        rolling = not (target.pair_locked or speed == 0.0)  # else no trend to follow
        ref, ref_rate, cancel = self._reference(torque_left_nm, torque_right_nm, brakes, rolling)
        h = self._period
        observer = self._observer
        observer.correct(chamber_torque_nm, speed_left_rad_s - speed_right_rad_s)
        k, c = self._stiffness, self._damping
        twist = self._twist
        twist_rate = (ref - k * twist) / c  # φ̇_r: k·φ_r + c·φ̇_r = r
        self._twist += h * twist_rate
        # Δ_ff = D_r − ŵ − d̂: D_r with the motors' lag τ_m inverted and J_red·φ̈_r; d̂ the filter's
        forward = (
            ref
            + self._lead_s * ref_rate
            + self._reduced / c * (ref_rate - k * twist_rate)
            - cancel
            - observer.disturbance_nm
        )
        acting, queued = self._in_flight  # what of the feedback is acting, and on its way
        feedback = self._feedback(twist, twist_rate, acting, queued)
        limit = self._limit
        left = limit(0.5 * u + forward - feedback, speed_left_rad_s)
        right = limit(u - left, speed_right_rad_s)
        if right != u - left:  # the right drive is at its limit: give the rest back to the left
            left = limit(u - right, speed_left_rad_s)
        sent = 0.5 * (left - right)
        observer.predict(sent, brakes)  # what was sent, limits and all
        lag = self._lag
        self._in_flight = (lag * acting + (1.0 - lag) * queued, sent - forward)
        self.command_left, self.command_right = left, right
        return left, right

    def _reference(
        self, torque_left_nm: float, torque_right_nm: float, brakes_nm: float, rolling: bool
    ) -> tuple[float, float, float]:
        """(r, ṙ, ŵ): T_d/i_r of the brakes one period on and its rate, and the brakes'
        differential w where the command will act; the brakes' trends updated first."""
        b_l, b_r = -torque_left_nm, -torque_right_nm
        h = self._period
        if not self._primed:
            self._brake_left, self._brake_right, self._primed = b_l, b_r, True
        gain = self._trend_gain
        self._trend_left += gain * ((b_l - self._brake_left) / h - self._trend_left)
        self._trend_right += gain * ((b_r - self._brake_right) / h - self._trend_right)
        self._brake_left, self._brake_right = b_l, b_r
        if not rolling:
            return self.transfer_torque_nm, 0.0, brakes_nm
        ahead = self._ahead_s
        ref = self._predicted(b_l, b_r, ahead)
        ref_rate = (self._predicted(b_l, b_r, ahead + h) - ref) / h
        # ŵ: w where the command will act, through the same delay and lag as D_r
        return (
            ref,
            ref_rate,
            brakes_nm + (ahead + self._lead_s) * 0.5 * (self._trend_right - self._trend_left),
        )

    def _feedback(self, twist: float, twist_rate: float, acting: float, queued: float) -> float:
        """K·(x̂ − x_r): the twist's and its rate's error from the filter's estimate, and the
        feedback's own torque acting and queued in the motors."""
        k_twist, k_rate, k_acting, k_queued = self._gains
        observer = self._observer
        return (
            k_twist * (observer.twist_rad - twist)
            + k_rate * (observer.twist_rate_rad_s - twist_rate)
            + k_acting * acting
            + k_queued * queued
        )

    def _predicted(self, brake_left_nm: float, brake_right_nm: float, ahead_s: float) -> float:
        """T_d/i_r of the brakes extrapolated by their trend `ahead_s` on, saturation included."""
        target = self.target
        left = brake_left_nm + ahead_s * self._trend_left
        right = brake_right_nm + ahead_s * self._trend_right
        limit_l, limit_r = target.left.adhesion_torque_nm, target.right.adhesion_torque_nm
        return self._ahead.update(
            limit_l if left > limit_l else left,
            limit_r if right > limit_r else right,
            target.wheel.track_speed,
        )
