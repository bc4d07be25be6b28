"""Both drive wheels at once: the vehicle a two-spindle bench follows.

On the paper's bench the two spindles are joined by a hard axle that
plays the vehicle's coupling mechanism: the vehicle runs straight and both drive wheels share one
speed ω_em. Per period, from the measured brake torques b_L, b_R (magnitudes at the spindle,
b = −T in loadsim's sign convention), each side's ground torque follows Fig. 7,

    g_i = min(b_i, T_φi),   T_φi = φ_i·N_i·r/i_r      (rolling: F_b = F_μ; once reached: φ·N)

and the common speed

    2·J_em·dω_em/dt = −(g_L + g_R) + R_L(ω_em) + R_R(ω_em)

(J_em = Vehicle.spindle_equivalent_inertia; R_i ≤ 0 the side's resistance share, as
`WheelTarget` has them). A side at its limit does not stop its wheel: its ground force saturates
and the difference is carried by the coupling, the transfer torque (physics.turning, with the
side forces F_i = g_i·i_r/r + half of every resistance and M_μβ from
quasistatic.steering_resistance)

    T_d = r·((F_2 − F_1)/2 − m·B·ψ̈/4),   at the spindle T_d/i_r   (= (g_R − g_L)/2 straight)

with ψ̈ ≠ 0 only when the yaw moment (F_2 − F_1)·B/2 beats M_μβ; R = a/ψ̈ (∞ when straight).
When both sides saturate the pair locks: the common wheel (2·J_w) is driven by the adhesion
torques against the brakes while the vehicle (2·(J_em − J_w)) slides on,

    2·J_w·dω/dt = −(b_L + b_R) + T_φL + T_φR,   2·(J_em − J_w)·dv/dt = −(T_φL + T_φR) + R_L + R_R

and it rolls again once the wheel has caught up with the vehicle. This is `VehicleWheel` with
both sides summed (inertias, limits, resistances) and driven by −(g_L + g_R), or by
−(b_L + b_R) when both sides are at their limits — so the same code integrates one side and the
pair.
"""

from __future__ import annotations

import math

from trackbench.loadsim.target import VehicleWheel, WheelTarget
from trackbench.physics import longitudinal, turning
from trackbench.physics.parameters import Road, Vehicle
from trackbench.physics.quasistatic import road_loads, steering_resistance


class Turning:
    """The model's transfer torque T_d/i_r and radius R from the two ground torques (spindle)."""

    __slots__ = (
        "_gauge",
        "_grade",
        "_lever",
        "_mass",
        "_radius",
        "_ratio",
        "_resistance",
        "_rolling",
        "_wind",
        "_yaw_inertia",
        "force_left_n",
        "force_right_n",
        "transfer_torque_nm",
        "yaw_acceleration",
    )

    def __init__(self, vehicle: Vehicle, road: Road) -> None:
        loads = road_loads(vehicle, road.alpha, road.beta)
        self._lever = vehicle.wheel_radius_m / vehicle.reducer_ratio  # ground force → spindle
        self._ratio = vehicle.reducer_ratio
        self._radius = vehicle.wheel_radius_m
        self._mass = vehicle.mass_kg
        self._gauge = vehicle.track_gauge_m
        self._yaw_inertia = vehicle.yaw_inertia
        self._rolling, self._grade = float(loads.rolling), float(loads.grade)
        # the wind force at 1 m/s is its coefficient: F_w = F_w(1)·v² (as WheelTarget.of)
        self._wind = float(
            longitudinal.wind_resistance(
                vehicle.air_density, vehicle.drag_coefficient, vehicle.frontal_area_m2, 1.0
            )
        )
        # M_μβ for a turn towards side 2 (s = +1) and towards side 1 (s = −1)
        self._resistance = tuple(
            float(steering_resistance(vehicle, loads, sign)[2]) for sign in (1.0, -1.0)
        )
        self.force_left_n = self.force_right_n = 0.0
        self.yaw_acceleration = 0.0
        self.transfer_torque_nm = 0.0

    def update(self, ground_left_nm: float, ground_right_nm: float, speed_rad_s: float) -> float:
        """T_d/i_r (N·m at the spindle) for these ground torques at this spindle speed."""
        lever = self._lever
        v = speed_rad_s * lever
        f1, f2 = turning.resultant_forces(
            ground_left_nm / lever,
            ground_right_nm / lever,
            self._rolling,
            self._wind * v * v,
            self._grade,
        )
        towards2, towards1 = self._resistance
        # physics.turning: ψ̈ = 0 while −M_1 ≤ (F2 − F1)·B/2 ≤ M_2, the usual case; skip numpy
        if -towards1 <= (f2 - f1) * 0.5 * self._gauge <= towards2:
            yaw = 0.0
        else:
            yaw = float(
                turning.yaw_acceleration(f1, f2, towards2, towards1, self._yaw_inertia, self._gauge)
            )
        t_d = turning.transfer_torque(f1, f2, self._mass, yaw, self._gauge, self._radius)
        self.force_left_n, self.force_right_n, self.yaw_acceleration = f1, f2, yaw
        self.transfer_torque_nm = float(t_d) / self._ratio
        return self.transfer_torque_nm

    @property
    def radius_m(self) -> float:
        """R (m), signed (positive towards side 2), ∞ while the vehicle keeps straight."""
        if self.yaw_acceleration == 0.0:  # physics.turning: R = ∞ when ψ̈ = 0 (skip numpy)
            return math.inf
        return float(
            turning.instantaneous_radius(
                self.force_left_n, self.force_right_n, self._mass, self.yaw_acceleration
            )
        )


def pair_target(left: WheelTarget, right: WheelTarget) -> WheelTarget:
    """Both sides as one wheel: inertias, adhesion limits and resistances summed."""
    return WheelTarget(
        inertia_kgm2=left.inertia_kgm2 + right.inertia_kgm2,
        wheel_inertia_kgm2=left.wheel_inertia_kgm2 + right.wheel_inertia_kgm2,
        adhesion_torque_nm=left.adhesion_torque_nm + right.adhesion_torque_nm,
        resistance_nm=left.resistance_nm + right.resistance_nm,
        wind_nm_s2=left.wind_nm_s2 + right.wind_nm_s2,
    )


class CoupledVehicle:
    """The running coupled target: `speed` is ω_em now; `step(T_L, T_R)` returns dω_em/dt."""

    __slots__ = (
        "ground_left_nm",
        "ground_right_nm",
        "left",
        "rate",
        "right",
        "saturated_left",
        "saturated_right",
        "turning",
        "wheel",
    )

    def __init__(self, vehicle: Vehicle, road: Road, speed_rad_s: float, period_s: float) -> None:
        self.left = WheelTarget.of(vehicle, road, 1)
        self.right = WheelTarget.of(vehicle, road, 2)
        self.wheel = VehicleWheel(pair_target(self.left, self.right), speed_rad_s, period_s)
        self.turning = Turning(vehicle, road)
        self.ground_left_nm = self.ground_right_nm = 0.0
        self.saturated_left = self.saturated_right = False
        self.rate = 0.0

    @property
    def speed(self) -> float:
        """ω_em (rad/s at the spindle), the common speed of both drive wheels."""
        return self.wheel.speed

    @property
    def pair_locked(self) -> bool:
        """Both sides at their limits: the wheels have locked, the vehicle slides on."""
        return self.wheel.locked

    @property
    def transfer_torque_nm(self) -> float:
        """The model's T_d/i_r (N·m at the spindle), positive when the right holds the left back."""
        return self.turning.transfer_torque_nm

    @property
    def radius_m(self) -> float:
        return self.turning.radius_m

    def step(self, torque_left_nm: float, torque_right_nm: float) -> float:
        """Hold the measured brake torques T_L, T_R (signed, N·m) over one period.

        Returns the realised rate (ω_em[k+1] − ω_em[k])/Ts; T_d/i_r and R are those of the period.
        """
        b_l, b_r = -torque_left_nm, -torque_right_nm
        limit_l, limit_r = self.left.adhesion_torque_nm, self.right.adhesion_torque_nm
        sat_l, sat_r = b_l >= limit_l, b_r >= limit_r
        g_l = limit_l if sat_l else b_l
        g_r = limit_r if sat_r else b_r
        self.saturated_left, self.saturated_right = sat_l, sat_r
        self.ground_left_nm, self.ground_right_nm = g_l, g_r
        wheel = self.wheel
        self.turning.update(g_l, g_r, wheel.track_speed)
        self.rate = wheel.step(-(b_l + b_r) if sat_l and sat_r else -(g_l + g_r))
        return self.rate
