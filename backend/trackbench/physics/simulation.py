"""Time-domain braking run of the whole vehicle on a mu-split road (physics.md Sections 2–3).

State: centre speed v, yaw rate ψ̇ (positive towards side 2) and heading ψ, per side the drive-
wheel speed, line pressure and rolling/locked mode. Each step holds the forces of its start (a
zero-order hold, as a digital model would) and advances:

    m·v̇ = −(F1 + F2)
    J·ψ̈ = (F2 − F1)·B/2 − s·M_s       turning towards s = sign(ψ̇) (s = +1: side 2); at rest it
                                        breaks away as physics.turning.yaw_acceleration says
    rolling side:  F_b = T_b/r − (J_w/r²)·a_i, wheel speed = v_i/r with v_{1,2} = v ± ψ̇·B/2:
                   the wheel's own inertia takes its share of the brake (as in the target's
                   J_eq = ½·m·r² + J_w, physics.md §2); a_i = −v̇_i
    locked side:   F_b = φ·N,  J_w·ω̇ = φ·N·r − T_b (the wheel spins down; it rolls again once
                   ω·r has caught up with the track, which needs T_b < φ·N·r)

The brakes blend retarder and mechanical brake by spindle speed (Fig. 27) and are the ones the
bench's twin and the reference use (`physics.brakes`): the commanded pressure reaches the caliper
through the valve's dead time and a first-order lag, the retarder's field through its own lag,
and the pads fade with the disc's temperature. The run ends when the slower track stops.
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass

import numpy as np

from trackbench.arrays import Array, BoolArray
from trackbench.physics import brakes as brk
from trackbench.physics import longitudinal, turning
from trackbench.physics.brakes import PA_PER_MPA
from trackbench.physics.parameters import Road, Vehicle
from trackbench.physics.quasistatic import road_loads, steering_resistance
from trackbench.physics.validation import ParameterError, finite, require

MAX_PRESSURE_MPA = 25.0  # above any brake line of this class; a typo guard, not physics


class ModelRangeError(ValueError):
    """The road is outside the model's range (`reasons` lists the warnings): no run is made."""

    def __init__(self, reasons: list[str]) -> None:
        self.reasons = reasons
        super().__init__("the road is outside the model's range: " + ", ".join(reasons))


@dataclass(frozen=True, slots=True)
class PressureProfile:
    """Commanded brake pressure p(t) in MPa: linear between points, held before and after."""

    times_s: tuple[float, ...]
    pressures_mpa: tuple[float, ...]

    def __post_init__(self) -> None:
        times, values = tuple(self.times_s), tuple(self.pressures_mpa)
        require(
            len(times) == len(values) and len(times) >= 1,
            "pressure_profile",
            "as many pressures as times, at least one",
            (len(times), len(values)),
        )
        require(
            all(finite(t) for t in times) and all(b > a for a, b in itertools.pairwise(times)),
            "pressure_profile.times_s",
            "finite, strictly increasing times",
            list(times),
        )
        require(
            all(finite(p) and 0 <= p <= MAX_PRESSURE_MPA for p in values),
            "pressure_profile.pressures_mpa",
            f"pressures between 0 and {MAX_PRESSURE_MPA:g} MPa",
            list(values),
        )
        object.__setattr__(self, "times_s", tuple(float(t) for t in times))
        object.__setattr__(self, "pressures_mpa", tuple(float(p) for p in values))

    @classmethod
    def constant(cls, pressure_mpa: float) -> PressureProfile:
        """The paper's stops: one pressure from the start (Section 5.3: 1, 2 or 3 MPa)."""
        return cls((0.0,), (pressure_mpa,))

    def at(self, t_s: float) -> float:
        """p(t) in MPa."""
        times, values = self.times_s, self.pressures_mpa
        k = bisect.bisect_right(times, t_s)
        if k == 0:
            return values[0]
        if k == len(times):
            return values[-1]
        w = (t_s - times[k - 1]) / (times[k] - times[k - 1])
        return values[k - 1] + w * (values[k] - values[k - 1])


@dataclass(frozen=True, slots=True)
class BrakingRun:
    """Time series of one stop. Per-side arrays have shape (n, 2): column 0 side 1, 1 side 2."""

    vehicle: Vehicle
    road: Road
    t_s: Array
    speed_mps: Array
    yaw_rate_rad_s: Array
    heading_rad: Array
    wheel_speed_rad_s: Array
    line_pressure_pa: Array
    brake_torque_nm: Array  # T_bem at the drive wheel
    locked: BoolArray
    ground_brake_force_n: Array
    resultant_force_n: Array  # F1, F2
    yaw_acceleration_rad_s2: Array
    radius_m: Array  # the paper's R = a/ψ̈, signed, inf when the vehicle keeps straight
    transfer_torque_nm: Array
    steering_moment_nm: Array  # M_μβ opposing the yaw of each step
    stopped: bool  # False when max_time_s ran out first

    @property
    def spindle_speed_rad_s(self) -> Array:
        """Wheel speed reflected to the bench spindle: ω·i_r."""
        return self.wheel_speed_rad_s * self.vehicle.reducer_ratio

    @property
    def track_speed_mps(self) -> Array:
        """v1 = v + ψ̇·B/2 (outer in a turn towards side 2), v2 = v − ψ̇·B/2."""
        half = 0.5 * self.vehicle.track_gauge_m * self.yaw_rate_rad_s
        return np.column_stack((self.speed_mps + half, self.speed_mps - half))

    def kinetic_energy_j(self) -> Array:
        """½·m·v² + ½·J·ψ̇² of the vehicle body and ½·J_w·ω² of each drive wheel."""
        v, w, wheels = self.speed_mps, self.yaw_rate_rad_s, self.wheel_speed_rad_s
        body = 0.5 * self.vehicle.mass_kg * v * v + 0.5 * self.vehicle.yaw_inertia * w * w
        spin = 0.5 * self.vehicle.wheel_inertia_kgm2 * np.sum(wheels * wheels, axis=1)
        return np.asarray(body + spin, dtype=np.float64)


def speed_from_spindle_rpm(vehicle: Vehicle, spindle_speed_rpm: float) -> float:
    """Vehicle speed (m/s) at a spindle speed: v = n·(2π/60)/i_r·r."""
    return spindle_speed_rpm / brk.RPM_PER_RAD_S / vehicle.reducer_ratio * vehicle.wheel_radius_m


def _range_warnings(vehicle: Vehicle, road: Road) -> list[str]:
    loads = road_loads(vehicle, road.alpha, road.beta)
    flags = {
        "lateral_sliding": loads.lateral_sliding,
        "partial_contact": loads.partial_contact,
        "rollover": loads.rollover,
    }
    return [name for name, flag in flags.items() if bool(flag)]


@dataclass(slots=True)
class _Track:
    """One side during a run: its brakes, line pressure, wheel speed and rolling/locked mode."""

    brakes: brk.BrakeSystem
    adhesion_limit_n: float
    vehicle: Vehicle
    wheel_speed: float
    side: brk.SideBrakes
    locked: bool = False
    pressure_pa: float = 0.0  # at the start of the step, the one that acts during it
    torque_nm: float = 0.0
    ground_force_n: float = 0.0

    def brake(self, pressure_command_pa: float) -> float:
        """Brake torque and ground force held over the step (Fig. 7); returns F_b (N). The
        brakes as the bench's twin and the reference have them: the valve's dead time and the
        line's lag, the retarder's field lag, the pads fading with the disc's temperature."""
        spindle = self.wheel_speed * self.vehicle.reducer_ratio
        retarder_on, mechanical_on = brk.blending(self.brakes, spindle)
        command = pressure_command_pa if mechanical_on else 0.0
        excitation = 1.0 if retarder_on else 0.0
        self.pressure_pa, retarder, mechanical = self.side.step(command, excitation, spindle)
        self.torque_nm = brk.wheel_brake_torque(self.brakes, retarder, mechanical)
        r = self.vehicle.wheel_radius_m
        if not self.locked and self.torque_nm >= self.adhesion_limit_n * r:
            self.locked = True
        self.ground_force_n = self.adhesion_limit_n if self.locked else self.torque_nm / r
        return self.ground_force_n

    @property
    def wheel_mass_kg(self) -> float:
        """The wheel's inertia at its track while it rolls with it, J_w/r²; 0 when locked."""
        return (
            0.0 if self.locked else self.vehicle.wheel_inertia_kgm2 / self.vehicle.wheel_radius_m**2
        )

    def advance_wheel(self, track_speed_mps: float, h_s: float) -> None:
        """Rolling: ω = v_i/r. Locked: J_w·ω̇ = φ·N·r − T_b, rolling again once ω·r ≥ v_i."""
        r = self.vehicle.wheel_radius_m
        if self.locked:
            spin = (self.adhesion_limit_n * r - self.torque_nm) / self.vehicle.wheel_inertia_kgm2
            self.wheel_speed = max(self.wheel_speed + spin * h_s, 0.0)
            self.locked = self.wheel_speed * r < track_speed_mps
        if not self.locked:
            self.wheel_speed = max(track_speed_mps, 0.0) / r


def _yaw_acceleration(
    yaw_rate: float,
    yaw_moment: float,
    resist_side2: float,
    resist_side1: float,
    J: float,
    dt: float,
) -> tuple[float, float, bool]:
    """(ψ̈, resisting moment, sticks): Coulomb-like steering resistance against the yaw rate.

    At rest the vehicle breaks away towards the side s whose drive s·M_z − M_s is positive (the
    larger, if both are: physics.turning.yaw_acceleration, in scalars: this runs every step);
    a negative M_s on a combined slope yaws it towards s against a smaller brake moment.
    Turning, the resistance opposes ψ̇, and a step that would reverse ψ̇ ends at ψ̇ = 0 instead.
    """
    if yaw_rate == 0.0:
        drive2, drive1 = yaw_moment - resist_side2, -yaw_moment - resist_side1
        if drive2 > 0.0 and drive2 >= drive1:
            return drive2 / J, resist_side2, False
        if drive1 > 0.0:
            return -drive1 / J, resist_side1, False
        return 0.0, (resist_side2 if yaw_moment > 0 else resist_side1), False
    resist = resist_side2 if yaw_rate > 0 else resist_side1
    acc = (yaw_moment - math.copysign(resist, yaw_rate)) / J
    if (yaw_rate + acc * dt) * yaw_rate < 0:
        return -yaw_rate / dt, resist, True
    return acc, resist, False


def _stop_fraction(speeds_now: tuple[float, float], speeds_next: tuple[float, float]) -> float:
    """Fraction of the step after which the first track speed reaches zero (1 if none does)."""
    frac = 1.0
    for now, nxt in zip(speeds_now, speeds_next, strict=True):
        if nxt <= 0.0:
            frac = min(frac, now / (now - nxt))
    return frac


def _check_run_inputs(
    vehicle: Vehicle, road: Road, initial_speed_mps: float, dt_s: float, max_time_s: float
) -> None:
    if not (finite(initial_speed_mps) and initial_speed_mps > 0):
        raise ParameterError("initial_speed_mps", "a positive finite speed", initial_speed_mps)
    if not (finite(dt_s) and 0 < dt_s <= 0.05):
        raise ParameterError("dt_s", "a time step in (0, 0.05] s", dt_s)
    if not (finite(max_time_s) and max_time_s > 0):
        raise ParameterError("max_time_s", "a positive duration", max_time_s)
    reasons = _range_warnings(vehicle, road)
    if reasons:
        raise ModelRangeError(reasons)


def simulate_stop(
    vehicle: Vehicle,
    road: Road,
    brakes: brk.BrakeSystem,
    profile: PressureProfile,
    initial_speed_mps: float,
    *,
    dt_s: float = 0.005,
    max_time_s: float = 120.0,
) -> BrakingRun:
    """Brake from `initial_speed_mps` until the slower track stops (or `max_time_s`).

    The default step, 5 ms, is 20 times shorter than the pressure lag and keeps the energy
    balance within 0.2 % (tests/physics/test_simulation.py).
    """
    _check_run_inputs(vehicle, road, initial_speed_mps, dt_s, max_time_s)
    loads = road_loads(vehicle, road.alpha, road.beta)
    # Per turn direction s = ±1 the steering resistance is constant during the run.
    resist_side2 = float(steering_resistance(vehicle, loads, 1.0)[2])
    resist_side1 = float(steering_resistance(vehicle, loads, -1.0)[2])
    rolling, grade = float(loads.rolling), float(loads.grade)
    m, J = vehicle.mass_kg, vehicle.yaw_inertia
    half_b = 0.5 * vehicle.track_gauge_m

    t, v, yaw_rate, heading = 0.0, float(initial_speed_mps), 0.0, 0.0
    tracks = [
        _Track(
            brakes,
            phi * float(n),
            vehicle,
            v / vehicle.wheel_radius_m,
            brk.SideBrakes(brakes, dt_s),
        )
        for phi, n in zip(road.phi, (loads.normal_load1, loads.normal_load2), strict=True)
    ]
    side1, side2 = tracks
    rows: list[tuple[float, ...]] = []
    stopped = False
    for _ in range(math.ceil(max_time_s / dt_s)):
        p_cmd = profile.at(t) * PA_PER_MPA
        fb1, fb2 = side1.brake(p_cmd), side2.brake(p_cmd)
        wind = longitudinal.wind_resistance(
            vehicle.air_density, vehicle.drag_coefficient, vehicle.frontal_area_m2, v
        )
        F1, F2 = turning.resultant_forces(fb1, fb2, rolling, wind, grade)
        # the rolling wheels' inertia: m·a = ΣF_i − Σk_i·a_i and J·ψ̈ = (F2' − F1')·B/2 − s·M_s
        # with a_{1,2} = a ∓ ψ̈·B/2 solved for a and ψ̈ (k_i = J_w/r², 0 for a locked wheel)
        k1, k2 = side1.wheel_mass_kg, side2.wheel_mass_kg
        mass, coupling = m + k1 + k2, (k2 - k1) * half_b
        decel_straight = (F1 + F2) / mass
        yaw_acc, resist, sticks = _yaw_acceleration(
            yaw_rate,
            (F2 - F1) * half_b - coupling * decel_straight,
            resist_side2,
            resist_side1,
            J + (k1 + k2) * half_b * half_b - coupling * coupling / mass,
            dt_s,
        )
        decel = decel_straight - coupling / mass * yaw_acc
        taken1, taken2 = k1 * (decel - yaw_acc * half_b), k2 * (decel + yaw_acc * half_b)
        fb1, fb2, F1, F2 = fb1 - taken1, fb2 - taken2, F1 - taken1, F2 - taken2
        rows.append(
            (
                t,
                v,
                yaw_rate,
                heading,
                side1.wheel_speed,
                side2.wheel_speed,
                side1.pressure_pa,
                side2.pressure_pa,
                side1.torque_nm,
                side2.torque_nm,
                side1.locked,
                side2.locked,
                fb1,
                fb2,
                F1,
                F2,
                yaw_acc,
                resist,
            )
        )

        v_next, yaw_next = v - decel * dt_s, yaw_rate + yaw_acc * dt_s
        frac = _stop_fraction(
            (v + yaw_rate * half_b, v - yaw_rate * half_b),
            (v_next + yaw_next * half_b, v_next - yaw_next * half_b),
        )
        h = frac * dt_s
        heading += (yaw_rate + 0.5 * yaw_acc * h) * h
        v -= decel * h
        yaw_rate = 0.0 if sticks and frac == 1.0 else yaw_rate + yaw_acc * h
        t += h
        side1.advance_wheel(v + yaw_rate * half_b, h)
        side2.advance_wheel(v - yaw_rate * half_b, h)
        if frac < 1.0:
            stopped = True
            break

    rows.append(
        (
            t,
            v,
            yaw_rate,
            heading,
            side1.wheel_speed,
            side2.wheel_speed,
            side1.side.actuators.pressure_pa,
            side2.side.actuators.pressure_pa,
            *rows[-1][8:],
        )
    )
    return _assemble(vehicle, road, np.array(rows, dtype=np.float64), stopped)


def _assemble(vehicle: Vehicle, road: Road, rows: Array, stopped: bool) -> BrakingRun:
    """Columns of the step records into a BrakingRun, with R and T_d from each step's forces."""
    F1, F2, yaw_acc = rows[:, 14], rows[:, 15], rows[:, 16]
    return BrakingRun(
        vehicle=vehicle,
        road=road,
        t_s=rows[:, 0],
        speed_mps=rows[:, 1],
        yaw_rate_rad_s=rows[:, 2],
        heading_rad=rows[:, 3],
        wheel_speed_rad_s=rows[:, 4:6],
        line_pressure_pa=rows[:, 6:8],
        brake_torque_nm=rows[:, 8:10],
        locked=rows[:, 10:12].astype(bool),
        ground_brake_force_n=rows[:, 12:14],
        resultant_force_n=rows[:, 14:16],
        yaw_acceleration_rad_s2=yaw_acc,
        radius_m=turning.instantaneous_radius(F1, F2, vehicle.mass_kg, yaw_acc),
        transfer_torque_nm=turning.transfer_torque(
            F1, F2, vehicle.mass_kg, yaw_acc, vehicle.track_gauge_m, vehicle.wheel_radius_m
        ),
        steering_moment_nm=rows[:, 17],
        stopped=stopped,
    )
