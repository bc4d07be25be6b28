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
motors' lag and delay, and its ringing and lag were the chamber error). Per period:

1. Targets: each brake's level and slope now (`trend`: a quadratic least-squares fit over its
   last TREND_SAMPLES samples) give b̂ = b_fit + m·Ts·ḃ, and y[k+m] = T_d/i_r of min(b̂_i, T_φi)
   (`Turning`, so the kink at the onset of saturation is predicted as well), m = 1 … n + 2: a
   command first moves the shaft's torque n + 2 periods on.
2. The shaft's state estimated (`shaft_observer`, issue 14): a steady-state Kalman filter of
   the mode fuses the chamber torque meter with ω_L − ω_R and gives φ̂, ω̂_d and d̂, a
   disturbance torque (the friction difference, unequal flywheels, a shaft unlike its model).
   On the raw speed difference the damping put the speed sensors' noise on the motors: the
   chamber torque read 12 N·m RMS from T_d at every pressure; on the estimate 0.7 N·m at 1 MPa.
3. The feed-forward (`shaft_reference`): the filter's own discrete model inverted, delay and
   lag included, so that on the model the shaft carries the targets exactly; Δ_ff takes out
   d̂ and the brakes' w = (b_R − b_L)/2 where the command will act, ŵ = w + (n + 1)·Ts·ẇ.
4. Δ = Δ_ff − K·(x̂ − x_r) on the error of the twist, its rate and the feedback's own part of
   the motors' torque acting and on its way, x_r the reference's state, K placed through the
   motors' delay and lag (`shaft_feedback`) with the error's mode at ω_cl = 1.5·ω_n,
   ζ_cl = 1.6.

k and ζ are the shaft identified at the run's first spin-up (`shaft_identification`: a
differential multisine, k and c fitted from the chamber meter and ω_L − ω_R), or the bench's
configured one (`SHAFT_MODEL`, the datasheet's) when the fit is refused; c = 2·ζ·sqrt(k·J_red);
the drives' lag τ_m is identified from the same multisine, their delay n is the plant's period
plus the link's measured latency (one more period in lockstep);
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
from trackbench.loadsim.shaft_reference import ShaftReference
from trackbench.loadsim.trend import Trend
from trackbench.loadsim.tuning import design
from trackbench.physics.parameters import Road, Vehicle

# the loop's model of the shaft: the bench's configured axle (k = 200 kN·m/rad, ζ = 0.3, its
# datasheet); the twin as built differs from it (bench/truth.py: k ×0.9, ζ ×1.2)
SHAFT_MODEL = Axle()
# assumption: the differential mode's closed loop, placed through the motors (shaft_feedback) at
# ω_cl = 1.5·ω_n of the shaft model (ω_n = sqrt(k/J_red), 61 rad/s for the twin as built),
# ζ_cl = 1.6 (two real poles, 0.35 and 2.8 × ω_cl). Chosen in dry runs of the 3 MPa stop, the
# loop on the shaft and drive lag identified at spin-up, 20 seeds (chamber E against the
# vehicle's own T_d, median / worst %, as built, k ×0.5, k ×2): ω_cl 1.5·ω_n 2.3/2.4, 2.4/2.4,
# 2.2/3.5. The earlier continuous reference chose it among 1.35–2·ω_n and ζ_cl 1.0–2.0 (its
# best 3.7/4.9, 5.2/6.2, 2.9/4.7; docs/load-simulation.md)
SHAFT_LOOP_RATIO = 1.5
SHAFT_LOOP_DAMPING = 1.6
# assumption: what the filter allows for the shaft model's own error, as a torque on the mode
# (N·m RMS a period). In the same dry runs with the datasheet's shaft, at 100 rad/s: with 0
# every shaft damped at ζ 0.1 diverged, and k ×2 at ζ 0.3; with 500 only k ×2 at ζ 0.1. On the
# identified shaft 200 gives 6.5 / 5.5 / 3.3 %, no better than 500
MODEL_TORQUE_NM = 500.0
# assumption: the brakes' level and slope from a quadratic fit over their last 41 samples
# (trend.py; 41 ms at 1 ms): the torque meters' 5 N·m noise reaches the slope as 0.05·σ/Ts, and
# a rise that slows over 0.1 s (the line pressure) is still a parabola over the window. Chosen
# in the same dry runs (median / worst %, as built, k ×0.5, k ×2): 21 samples 2.1/5.1, 2.2/4.7,
# 2.3/6.3; 31 1.8/3.8, 1.8/3.4, 1.7/5.0; 41 2.3/2.4, 2.4/2.4, 2.2/3.5; 51 3.0/3.2, 3.1/3.3,
# 3.1/3.3 (11 samples, the raw b as the level: 3.1/8.6, 3.2/8.3, 3.5/9.5). Shorter windows let
# the noise move the predicted kink of saturation a period early (the worst seed's chamber ran
# 12 N·m ahead of T_d), longer ones read the slope of a curve as a parabola's. The cost: a step
# in a brake, faster than any, is followed through the window (shaft_step: 70–90 % overshoot).
# The 3 ms first-order filter of the backward difference it replaced read the slope 3.5 ms late
TREND_SAMPLES = 41


def observer_model(
    bench: Bench, shaft: Axle, inertia_kgm2: float, period_s: float, delay_periods: int = 1
) -> ObserverModel:
    """The shaft filter's model for sides of `inertia_kgm2` each, on `shaft` and the drives'
    lag and delay (as configured or identified)."""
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
        delay_periods=delay_periods,
    )


def prepare_axle(
    bench: Bench,
    period_s: float,
    shaft: Axle = SHAFT_MODEL,
    inertia_kgm2: float | None = None,
    delay_periods: int = 1,
) -> None:
    """Solve the shaft filter's and feedback's gains for a run's hard axle now (1–5 ms), so
    that no brake step's first period pays for them (a real bench's clock does not wait)."""
    bench, j = engaged(bench, period_s, inertia_kgm2)
    model = observer_model(bench, shaft, j, period_s, delay_periods)
    steady_gain(model)
    feedback_gains(model)


def feedback_gains(model: ObserverModel) -> tuple[float, ...]:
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
        "_ahead_periods",
        "_gains",
        "_in_flight",
        "_lag",
        "_limit",
        "_observer",
        "_period",
        "_reference",
        "_trend_left",
        "_trend_right",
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
        delay_periods: int = 1,
    ) -> None:
        """`inertia_kgm2`: J0 + engaged flywheels of each side (nominal; None: all engaged);
        `shaft`, `bench`'s drives' lag and `delay_periods`: as configured or identified (not the
        twin's own)."""
        bench, j = engaged(bench, period_s, inertia_kgm2)
        self.target = CoupledVehicle(vehicle, road, speed_rad_s, period_s)
        self.controller: Controller = make_controller(
            variant, design(pair_bench(bench), 2.0 * j), speed_rad_s
        )
        self._limit = bench.motor.limit
        self._period = period_s
        self.shaft = shaft
        model = observer_model(bench, shaft, j, period_s, delay_periods)
        self._gains = feedback_gains(model)
        self._lag = math.exp(-period_s / model.motor_lag_s)
        # the command's deviation from the feed-forward: acting, then queued (oldest first)
        self._in_flight = [0.0] * (1 + delay_periods)
        self._observer = ShaftObserver(model)
        self._reference = ShaftReference(model)
        self._ahead_periods = delay_periods + 2  # a command moves the shaft's torque this late
        self._ahead = Turning(vehicle, road)  # T_d of the predicted brakes (own state)
        self._trend_left = Trend(TREND_SAMPLES, period_s)  # the brakes' slopes ḃ
        self._trend_right = Trend(TREND_SAMPLES, period_s)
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
        targets, brakes_ahead = self._targets(torque_left_nm, torque_right_nm, brakes, rolling)
        observer = self._observer
        observer.correct(chamber_torque_nm, speed_left_rad_s - speed_right_rad_s)
        reference = self._reference
        twist, twist_rate = reference.twist_rad, reference.twist_rate_rad_s  # x_r[k]
        forward = reference.step(targets, brakes_ahead, observer.disturbance_nm)
        feedback = self._feedback(twist, twist_rate)
        limit = self._limit
        left = limit(0.5 * u + forward - feedback, speed_left_rad_s)
        right = limit(u - left, speed_right_rad_s)
        if right != u - left:  # the right drive is at its limit: give the rest back to the left
            left = limit(u - right, speed_left_rad_s)
        sent = 0.5 * (left - right)
        observer.predict(sent, brakes)  # what was sent, limits and all
        lag, flight = self._lag, self._in_flight
        self._in_flight = [lag * flight[0] + (1.0 - lag) * flight[1], *flight[2:], sent - forward]
        self.command_left, self.command_right = left, right
        return left, right

    def _targets(
        self, torque_left_nm: float, torque_right_nm: float, brakes_nm: float, rolling: bool
    ) -> tuple[list[float], float]:
        """(y[k+1 … k+n+2], ŵ[k+n+1]): T_d/i_r of the brakes predicted by their trends, and
        the brakes' differential where the command acts; the trends updated first."""
        b_l, b_r = -torque_left_nm, -torque_right_nm
        h = self._period
        slope_left, slope_right = self._trend_left.update(b_l), self._trend_right.update(b_r)
        if not rolling:
            return [self.transfer_torque_nm] * self._ahead_periods, brakes_nm
        predicted, ahead = self._predicted, self._ahead_periods
        level_l, level_r = self._trend_left.level, self._trend_right.level
        targets = [predicted(level_l, level_r, n * h) for n in range(1, ahead + 1)]
        trend = 0.5 * (slope_right - slope_left)
        return targets, brakes_nm + (ahead - 1) * h * trend

    def _feedback(self, twist: float, twist_rate: float) -> float:
        """K·(x̂ − x_r): the twist's and its rate's error from the filter's estimate, and the
        feedback's own torque acting and queued in the motors."""
        gains, observer = self._gains, self._observer
        error = gains[0] * (observer.twist_rad - twist)
        error += gains[1] * (observer.twist_rate_rad_s - twist_rate)
        for gain, torque in zip(gains[2:], self._in_flight, strict=True):
            error += gain * torque
        return error

    def _predicted(self, brake_left_nm: float, brake_right_nm: float, ahead_s: float) -> float:
        """T_d/i_r of the brakes extrapolated by their trend `ahead_s` on, saturation included."""
        target = self.target
        left = brake_left_nm + ahead_s * self._trend_left.slope
        right = brake_right_nm + ahead_s * self._trend_right.slope
        limit_l, limit_r = target.left.adhesion_torque_nm, target.right.adhesion_torque_nm
        return self._ahead.update(
            limit_l if left > limit_l else left,
            limit_r if right > limit_r else right,
            target.wheel.track_speed,
        )
