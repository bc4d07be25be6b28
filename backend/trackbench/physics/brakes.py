"""Braking system of one side (physics.md Section 2): retarder, mechanical brake, blending.

Torques are magnitudes, positive when braking. Retarder and mechanical torques are given at the
spindle (the motor side of the side reducer, where the bench's brakes sit); each source has its own
ratio to the wheel, so the paper's `T_bem = i_r·(T_bh + T_bmec + T_motor)` and its unbracketed
print `i_r·T_bh + T_bmec + T_motor` are both one setting away.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field

from trackbench.physics.validation import ParameterError, finite, positive, require

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
PA_PER_MPA = 1e6  # line pressures are commanded and reported in MPa


@dataclass(frozen=True, slots=True)
class Disc:
    """The mechanical brake's disc as one thermal mass: C·dϑ/dt = T_mech·ω − h·(ϑ − ϑ_amb)."""

    heat_capacity_j_k: float = 6900.0  # assumption: 15 kg of cast iron × 460 J/(kg·K)
    cooling_w_k: float = 25.0  # assumption: convection of a ventilated disc at test speed
    ambient_c: float = 25.0  # assumption: test chamber air

    def __post_init__(self) -> None:
        positive("heat_capacity_j_k", self.heat_capacity_j_k)
        require(
            finite(self.cooling_w_k) and self.cooling_w_k >= 0.0,
            "cooling_w_k",
            "a conductance ≥ 0 W/K",
            self.cooling_w_k,
        )

    def step(
        self, temperature_c: float, mechanical_nm: float, speed_rad_s: float, dt_s: float
    ) -> float:
        """The disc's temperature one step later (forward Euler; its time constant is minutes)."""
        cooling = self.cooling_w_k * (temperature_c - self.ambient_c)
        heat = mechanical_nm * abs(speed_rad_s) - cooling
        return temperature_c + heat / self.heat_capacity_j_k * dt_s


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
    # assumption: the servo valve's dead time before the line's lag (benches: 10–30 ms)
    pressure_dead_time_s: float = 0.01
    # F: Telma: an eddy-current retarder switches in ≈ 120 ms ≈ 3τ; its field as a first-order lag
    retarder_time_constant_s: float = 0.04
    # fade of the pads' friction with the disc's temperature: F: sintered pads stable to 450 °C
    # (Kateel datasheet); I: −10 % per 100 K beyond it (twin-truth.md: −10…−20 % at 450 °C)
    fade_onset_c: float = 450.0
    fade_per_100k: float = 0.10
    disc: Disc = field(default_factory=Disc)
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
            "fade_onset_c",
        ):
            positive(name, getattr(self, name))
        for name in ("pressure_dead_time_s", "retarder_time_constant_s", "fade_per_100k"):
            require(
                finite(getattr(self, name)) and getattr(self, name) >= 0.0,
                name,
                "a number ≥ 0",
                getattr(self, name),
            )
        require(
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


def with_blending(blending: Mapping[str, float]) -> BrakeSystem:
    """The default brakes with a run's blending thresholds, those it gives (ParameterError when
    they are out of order)."""
    brakes = BrakeSystem()
    return dataclasses.replace(
        brakes,
        retarder_only_above_rpm=blending.get(
            "retarder_only_above_rpm", brakes.retarder_only_above_rpm
        ),
        mechanical_only_below_rpm=blending.get(
            "mechanical_only_below_rpm", brakes.mechanical_only_below_rpm
        ),
    )


def retarder_torque(
    brakes: BrakeSystem, spindle_speed_rad_s: float, excitation: float = 1.0
) -> float:
    """Eddy-current retarder torque at the spindle (N·m) at a spindle speed, excitation in [0, 1].

    T = u·T_peak·2x/(1 + x²), x = n/n_c: zero at standstill, peak at n_c, falling above it.
    """
    x = abs(spindle_speed_rad_s) * RPM_PER_RAD_S / brakes.retarder_critical_speed_rpm
    return excitation * brakes.retarder_peak_torque_nm * 2.0 * x / (1.0 + x * x)


def mechanical_torque(
    brakes: BrakeSystem, line_pressure_pa: float, disc_c: float | None = None
) -> float:
    """Mechanical brake torque at the spindle (N·m) from the line pressure (Pa), never negative;
    faded at the disc's temperature `disc_c` (°C) when given."""
    torque = brakes.mechanical_gain_nm_per_pa * max(line_pressure_pa, 0.0)
    if disc_c is None:
        return torque
    return torque * fade(brakes.fade_onset_c, brakes.fade_per_100k, disc_c)


def fade(onset_c: float, per_100k: float, disc_c: float) -> float:
    """The pads' friction at the disc's temperature against their cold friction: 1 up to the
    onset, then falling `per_100k` per 100 K (never below 0)."""
    return max(1.0 - per_100k * max(disc_c - onset_c, 0.0) / 100.0, 0.0)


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
        positive("pressure_time_constant_s", self.time_constant_s)
        require(finite(self.pressure_pa), "pressure_pa", "a finite number", self.pressure_pa)

    def step(self, command_pa: float, dt_s: float) -> float:
        """Advance by dt with the command held; returns the new line pressure (Pa)."""
        if dt_s != self._dt_s:  # the loop's period rarely changes: keep exp() out of each step
            self._dt_s, self._decay = dt_s, math.exp(-dt_s / self.time_constant_s)
        self.pressure_pa = command_pa + (self.pressure_pa - command_pa) * self._decay
        return self.pressure_pa


class BrakeActuators:
    """One side's brake actuators, stepped once per period: the pressure command through the
    valve's dead time (whole periods) into the line's first-order lag, the retarder's
    excitation through its field's first-order lag (exact for a held command). `step` returns
    what acts on the disc this period: the line pressure (Pa) and the field (0–1)."""

    __slots__ = ("_field_step", "_line", "excitation", "lag", "period_s")

    def __init__(
        self,
        pressure_time_constant_s: float,
        pressure_dead_time_s: float,
        retarder_time_constant_s: float,
        period_s: float,
    ) -> None:
        positive("period_s", period_s)
        self.period_s = period_s
        self.lag = PressureLag(pressure_time_constant_s)
        periods = round(pressure_dead_time_s / period_s)
        self._line: deque[float] = deque([0.0] * (periods + 1), maxlen=periods + 1)
        tau = retarder_time_constant_s
        self._field_step = 1.0 - math.exp(-period_s / tau) if tau > 0 else 1.0
        self.excitation = 0.0

    @classmethod
    def of(cls, brakes: BrakeSystem, period_s: float) -> BrakeActuators:
        return cls(
            brakes.pressure_time_constant_s,
            brakes.pressure_dead_time_s,
            brakes.retarder_time_constant_s,
            period_s,
        )

    @property
    def pressure_pa(self) -> float:
        return self.lag.pressure_pa

    def step(self, pressure_cmd_pa: float, excitation_cmd: float) -> tuple[float, float]:
        self.excitation += (excitation_cmd - self.excitation) * self._field_step
        acting = self.lag.pressure_pa
        self._line.append(pressure_cmd_pa)
        self.lag.step(self._line[0], self.period_s)
        return acting, self.excitation


class SideBrakes:
    """One side's brakes as the models have them, stepped once a period: the actuators, the
    pads fading at their disc's temperature, the disc heated by the mechanical brake. The
    reference vehicle and the time-domain stop step the same; the twin has its own truth."""

    __slots__ = ("actuators", "brakes", "disc_c", "period_s")

    def __init__(self, brakes: BrakeSystem, period_s: float, disc_c: float | None = None) -> None:
        self.brakes, self.period_s = brakes, period_s
        self.actuators = BrakeActuators.of(brakes, period_s)
        self.disc_c = brakes.disc.ambient_c if disc_c is None else disc_c

    def step(
        self, pressure_cmd_pa: float, excitation_cmd: float, spindle_speed_rad_s: float
    ) -> tuple[float, float, float]:
        """(line pressure acting (Pa), retarder torque, mechanical torque (N·m, spindle))."""
        brakes = self.brakes
        pressure, field_ = self.actuators.step(pressure_cmd_pa, excitation_cmd)
        mechanical = mechanical_torque(brakes, pressure, self.disc_c)
        self.disc_c = brakes.disc.step(self.disc_c, mechanical, spindle_speed_rad_s, self.period_s)
        return pressure, retarder_torque(brakes, spindle_speed_rad_s, field_), mechanical
