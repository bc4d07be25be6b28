"""The target G_em: one drive wheel of the physics library's vehicle, reflected to the spindle.

Rolling (physics.md §2, divided by i_r² and with torques at the spindle):

    J_em·dω/dt = T + R(ω),   J_em = J_eq/i_r² (Vehicle.spindle_equivalent_inertia)

with R(ω) ≤ 0 the side's share of the driving resistances, (F_f + F_i + F_w)/2·r/i_r. Once the
brake torque reaches the side's adhesion limit T_φ = φ·N·r/i_r (Fig. 7) the wheel locks: the
track (half the vehicle, inertia J_em − J_w) is braked by T_φ and the resistances, and the wheel
alone (J_w = wheel_inertia_kgm2/i_r²) is driven by T_φ against the brake:

    (J_em − J_w)·dω_track/dt = −T_φ + R(ω_track),   J_w·dω/dt = T + T_φ

It rolls again when the wheel has caught up with the track, which needs |T| < T_φ (as
physics.simulation). ω_em is the wheel's speed at the spindle; speeds stay ≥ 0.
"""

from __future__ import annotations

from dataclasses import dataclass

from trackbench.physics import ground, longitudinal
from trackbench.physics.parameters import Road, Vehicle
from trackbench.physics.quasistatic import road_loads
from trackbench.physics.validation import ParameterError, positive


@dataclass(frozen=True, slots=True)
class WheelTarget:
    """Parameters of one side's G_em at the spindle (SI units)."""

    inertia_kgm2: float  # J_em, rolling
    wheel_inertia_kgm2: float  # J_w, the wheel alone
    adhesion_torque_nm: float  # T_φ = φ·N·r/i_r
    resistance_nm: float  # constant part of −R: (F_f + F_i)/2·r/i_r
    wind_nm_s2: float  # −R grows by this times ω² (F_w/2 reflected)

    def __post_init__(self) -> None:
        for name in ("inertia_kgm2", "wheel_inertia_kgm2", "adhesion_torque_nm"):
            positive(name, getattr(self, name))
        if self.wheel_inertia_kgm2 >= self.inertia_kgm2:
            raise ParameterError(
                "wheel_inertia_kgm2",
                f"less than inertia_kgm2 ({self.inertia_kgm2})",
                self.wheel_inertia_kgm2,
            )

    @classmethod
    def of(cls, vehicle: Vehicle, road: Road, side: int) -> WheelTarget:
        """Side 1 (low adhesion) or 2 of `vehicle` on `road`, from the physics library."""
        if side not in (1, 2):
            raise ParameterError("side", "1 (low adhesion) or 2", side)
        loads = road_loads(vehicle, road.alpha, road.beta)
        limits = ground.adhesion_limits(
            road.phi[0], road.phi[1], loads.normal_load1, loads.normal_load2
        )
        lever = vehicle.wheel_radius_m / vehicle.reducer_ratio  # ground force → spindle torque
        # The wind force at 1 m/s is its coefficient: F_w = F_w(1)·v², v = ω·lever.
        wind = float(
            longitudinal.wind_resistance(
                vehicle.air_density, vehicle.drag_coefficient, vehicle.frontal_area_m2, 1.0
            )
        )
        return cls(
            inertia_kgm2=vehicle.spindle_equivalent_inertia,
            wheel_inertia_kgm2=vehicle.wheel_inertia_kgm2 / vehicle.reducer_ratio**2,
            adhesion_torque_nm=float(limits[side - 1]) * lever,
            resistance_nm=0.5 * float(loads.rolling + loads.grade) * lever,
            wind_nm_s2=0.5 * wind * lever**3,
        )

    def resistance(self, speed_rad_s: float) -> float:
        """R(ω) ≤ 0 while moving, 0 at rest (N·m at the spindle)."""
        if speed_rad_s <= 0.0:
            return 0.0
        return -(self.resistance_nm + self.wind_nm_s2 * speed_rad_s * speed_rad_s)


class VehicleWheel:
    """The running target: `speed` is ω_em now; `step(T)` returns dω_em/dt and advances."""

    __slots__ = ("_period", "locked", "params", "speed", "track_speed")

    def __init__(self, params: WheelTarget, speed_rad_s: float, period_s: float) -> None:
        positive("period_s", period_s)
        self.params = params
        self.speed = speed_rad_s
        self.track_speed = speed_rad_s
        self.locked = False
        self._period = period_s

    def step(self, torque_nm: float) -> float:
        """Hold the measured test torque T (signed, N·m) over one period; returns dω_em/dt.

        The rate returned is the realised one, (ω_em[k+1] − ω_em[k])/Ts, so it is zero at rest.
        """
        p, h = self.params, self._period
        start = self.speed
        if not self.locked and torque_nm <= -p.adhesion_torque_nm:
            self.locked = True
        if not self.locked:
            w = start + h * (torque_nm + p.resistance(start)) / p.inertia_kgm2
            self.speed = self.track_speed = w if w > 0.0 else 0.0
            return (self.speed - start) / h
        v = self.track_speed
        v += h * (p.resistance(v) - p.adhesion_torque_nm) / (p.inertia_kgm2 - p.wheel_inertia_kgm2)
        w = start + h * (torque_nm + p.adhesion_torque_nm) / p.wheel_inertia_kgm2
        self.track_speed = v = v if v > 0.0 else 0.0
        self.speed = w if w > 0.0 else 0.0
        if self.speed >= v:  # caught up: the wheel rolls with the track again
            self.speed, self.locked = v, False
        return (self.speed - start) / h
