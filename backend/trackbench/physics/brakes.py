"""Braking system of one side (physics.md Section 2): retarder, mechanical brake, blending.

Torques are magnitudes, positive when braking. Retarder and mechanical torques are given at the
spindle (the motor side of the side reducer, where the bench's brakes sit); each source has its own
ratio to the wheel, so the paper's `T_bem = i_r·(T_bh + T_bmec + T_motor)` and its unbracketed
print `i_r·T_bh + T_bmec + T_motor` are both one setting away.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from trackbench.physics.parameters import ParameterError, _finite, _positive, _require

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
PA_PER_MPA = 1e6  # line pressures are commanded and reported in MPa


@dataclass(frozen=True, slots=True)
class BrakeSystem:
    """Brake parameters of one side; both sides of the bench carry the same brakes."""

    retarder_ratio: float = 3.8  # Table 1 i_r: the retarder acts on the spindle
    mechanical_ratio: float = 3.8  # Table 1 i_r: the mechanical brake acts on the spindle
    motor_ratio: float = 3.8  # Table 1 i_r: the drive motor acts on the spindle
    # Mechanical brake: T = 2·μ_pad·p·A_piston·r_eff·n_pistons (two friction faces per disc).
    # With these values 2.51 kN·m/MPa at the spindle: side 1 of the default vehicle locks near
    # 2.2 MPa (mechanical alone) and side 2 never does within the paper's 1–3 MPa (physics.md §2).
    pad_friction: float = 0.4  # assumption: organic/sintered pad on steel
    piston_diameter_m: float = 0.1  # assumption
    effective_radius_m: float = 0.2  # assumption: mean friction radius of the disc
    piston_count: int = 2  # assumption
    pressure_time_constant_s: float = 0.1  # assumption: hydraulic line + caliper, 0.05–0.15 s
    # Eddy-current retarder (the paper's bench, Section 5.3), curve of Wouterse (1991):
    # T(n) = T_peak·2·(n/n_c) / (1 + (n/n_c)²), a maximum T_peak at the critical speed n_c.
    # assumption, at the spindle: the largest peak that keeps side 2 rolling at 3 MPa on all three
    # Table 2 roads, as physics.md §2 asks (lateral slope: side 2's limit 8.18 kN·m, the 3 MPa
    # mechanical brake 7.54 kN·m, so the retarder may add ≈ 0.6 kN·m in the blended band)
    retarder_peak_torque_nm: float = 600.0
    retarder_critical_speed_rpm: float = 800.0  # assumption
    # Blending (Fig. 27): retarder alone above the upper threshold, both between, mechanical below.
    retarder_only_above_rpm: float = 1000.0  # paper Section 5.3
    mechanical_only_below_rpm: float = 500.0  # paper Section 5.3
    mechanical_gain_nm_per_pa: float = field(init=False)  # derived: 2·μ_pad·A·r_eff·n

    def __post_init__(self) -> None:
        for name in (
            "retarder_ratio",
            "mechanical_ratio",
            "motor_ratio",
            "pad_friction",
            "piston_diameter_m",
            "effective_radius_m",
            "pressure_time_constant_s",
            "retarder_peak_torque_nm",
            "retarder_critical_speed_rpm",
            "retarder_only_above_rpm",
            "mechanical_only_below_rpm",
        ):
            _positive(name, getattr(self, name))
        _require(
            isinstance(self.piston_count, int) and self.piston_count >= 1,
            "piston_count",
            "a whole number of pistons ≥ 1",
            self.piston_count,
        )
        if self.mechanical_only_below_rpm > self.retarder_only_above_rpm:
            raise ParameterError(
                "mechanical_only_below_rpm",
                f"a threshold at or below retarder_only_above_rpm ({self.retarder_only_above_rpm})",
                self.mechanical_only_below_rpm,
            )
        area = math.pi * self.piston_diameter_m**2 / 4.0
        gain = 2.0 * self.pad_friction * area * self.effective_radius_m * self.piston_count
        object.__setattr__(self, "mechanical_gain_nm_per_pa", gain)  # N·m per Pa at the spindle


def retarder_torque(
    brakes: BrakeSystem, spindle_speed_rad_s: float, excitation: float = 1.0
) -> float:
    """Eddy-current retarder torque at the spindle (N·m) at a spindle speed, excitation in [0, 1].

    T = u·T_peak·2x/(1 + x²), x = n/n_c: zero at standstill, peak at n_c, falling above it.
    """
    x = abs(spindle_speed_rad_s) * RPM_PER_RAD_S / brakes.retarder_critical_speed_rpm
    return excitation * brakes.retarder_peak_torque_nm * 2.0 * x / (1.0 + x * x)


def mechanical_torque(brakes: BrakeSystem, line_pressure_pa: float) -> float:
    """Mechanical brake torque at the spindle (N·m) from the line pressure (Pa), never negative."""
    return brakes.mechanical_gain_nm_per_pa * max(line_pressure_pa, 0.0)


def blending(brakes: BrakeSystem, spindle_speed_rad_s: float) -> tuple[bool, bool]:
    """(retarder on, mechanical on) at a spindle speed, as the paper's bench blends (Fig. 27)."""
    n_rpm = abs(spindle_speed_rad_s) * RPM_PER_RAD_S
    if n_rpm > brakes.retarder_only_above_rpm:
        return True, False
    if n_rpm >= brakes.mechanical_only_below_rpm:
        return True, True
    return False, True


def wheel_brake_torque(
    brakes: BrakeSystem,
    retarder_nm: float,
    mechanical_nm: float,
    motor_nm: float = 0.0,
) -> float:
    """T_bem at the drive wheel: each spindle-side source times its own ratio (physics.md §2)."""
    return (
        brakes.retarder_ratio * retarder_nm
        + brakes.mechanical_ratio * mechanical_nm
        + brakes.motor_ratio * motor_nm
    )


@dataclass(slots=True)
class PressureLag:
    """First-order line-pressure lag τ·ṗ = p_cmd − p, discretised exactly for a held command.

    p[k+1] = p_cmd + (p[k] − p_cmd)·exp(−Δt/τ); exact for a command held over the step, so the
    result does not depend on the step size.
    """

    time_constant_s: float
    pressure_pa: float = 0.0
    _dt_s: float = field(default=0.0, init=False, repr=False)
    _decay: float = field(default=0.0, init=False, repr=False)

    def __post_init__(self) -> None:
        _positive("pressure_time_constant_s", self.time_constant_s)
        _require(_finite(self.pressure_pa), "pressure_pa", "a finite number", self.pressure_pa)

    def step(self, command_pa: float, dt_s: float) -> float:
        """Advance by dt with the command held; returns the new line pressure (Pa)."""
        if dt_s != self._dt_s:  # the loop's period rarely changes: keep exp() out of each step
            self._dt_s, self._decay = dt_s, math.exp(-dt_s / self.time_constant_s)
        self.pressure_pa = command_pa + (self.pressure_pa - command_pa) * self._decay
        return self.pressure_pa
