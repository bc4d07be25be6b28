"""Quasi-static state of the vehicle on a mu-split road: every Section 3 quantity at once.

`evaluate_states` takes numpy arrays of states (road, brake forces, speed; broadcast together) for
one vehicle and returns arrays; `evaluate` is the same for one `Road`. Quantities that the model
cannot give in a state (outside its range: lateral sliding, partial contact, rollover) are NaN.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from trackbench.arrays import Array, BoolArray
from trackbench.physics import ground, longitudinal, turning
from trackbench.physics.ground import ArrayLike, F
from trackbench.physics.parameters import Road, Vehicle

LOCK_BOTH, LOCK_SIDE1, LOCK_SIDE2 = 0, 1, 2
_LOCK_TOLERANCE = 1e-9  # relative: adhesion limits this close lock "both" at once
_BLOCK = 1 << 14  # states per block of the vectorised evaluation


@dataclass(frozen=True, slots=True)
class QuasiStatic:
    """Arrays of one shape; forces in N, moments in N·m, lengths in m, angles in rad."""

    normal_load1: Array
    normal_load2: Array
    adhesion_limit1: Array
    adhesion_limit2: Array
    ground_brake1: Array
    ground_brake2: Array
    locked1: BoolArray
    locked2: BoolArray
    lock_first: Array  # LOCK_SIDE1, LOCK_SIDE2 or LOCK_BOTH under equal brake forces
    beta_critical: Array
    x0: Array
    y0: Array
    lam: Array  # signed turning-centre offset along the track (rearward positive)
    steering_moment: Array  # M_μ
    steering_moment_total: Array  # M_μβ (= M_μ off a lateral slope)
    resultant1: Array
    resultant2: Array
    yaw_acceleration: Array
    radius: Array  # signed, +inf when straight
    transfer_torque: Array
    lateral_sliding: BoolArray
    partial_contact: BoolArray
    rollover: BoolArray


@dataclass(frozen=True, slots=True)
class RoadLoads:
    """What the slope does to the vehicle, independent of the brakes (floats or arrays)."""

    normal: F  # G·cosα·cosβ
    grade: F  # G·sinα, along the track, retarding uphill
    lateral: F  # G·cosα·sinβ, towards side 1
    x0: F
    y0: F
    normal_load1: F
    normal_load2: F
    lateral_capacity: F  # W = μ1·N1 + μ2·N2, the largest lateral ground force
    rolling: F  # F_f = f·(N1 + N2)
    rollover: F  # |y0| ≥ B/2: the upper track lifts
    partial_contact: F  # |x0| > L/6: one end of the track unloads
    lateral_sliding: F  # |F_lat| ≥ W: λ would pass L/2


def road_loads(vehicle: Vehicle, alpha_rad: F, beta_rad: F) -> RoadLoads:
    """Normal loads, pressure-centre offsets, resistances and range flags on a slope."""
    L, B = vehicle.track_length_m, vehicle.track_gauge_m
    mu1, mu2 = vehicle.lateral_resistance
    normal, grade, lateral = ground.gravity_components(vehicle.weight_n, alpha_rad, beta_rad)
    x0, y0 = ground.pressure_centre_offsets(
        vehicle.cg_height_m,
        vehicle.cg_offset_m,
        vehicle.cg_lateral_offset_m,
        normal,
        grade,
        lateral,
    )
    n1, n2 = ground.normal_loads(normal, y0, B)
    capacity = mu1 * n1 + mu2 * n2
    return RoadLoads(
        normal=normal,
        grade=grade,
        lateral=lateral,
        x0=x0,
        y0=y0,
        normal_load1=n1,
        normal_load2=n2,
        lateral_capacity=capacity,
        rolling=longitudinal.rolling_resistance(vehicle.rolling_resistance, normal),
        rollover=np.abs(y0) >= 0.5 * B,
        partial_contact=np.abs(x0) > L / 6.0,
        lateral_sliding=np.abs(lateral) >= capacity,
    )


def steering_resistance(vehicle: Vehicle, loads: RoadLoads, turn_sign: F) -> tuple[F, F, F]:
    """(λ, M_μ, M_μβ) for a turn towards side 2 (s = +1) or side 1 (s = −1)."""
    L = vehicle.track_length_m
    lam = ground.turning_centre_offset(
        loads.x0, loads.lateral, loads.lateral_capacity, turn_sign, L
    )
    # Both tracks share x0 and λ, so the shape factor is common: M_μ = W·(L/4)·shape.
    m_mu = ground.track_steering_moment(1.0, loads.lateral_capacity, loads.x0, lam, L)
    m_total = ground.net_steering_moment(m_mu, loads.lateral, turn_sign, vehicle.cg_offset_m, lam)
    return lam, m_mu, m_total


def evaluate_states(
    vehicle: Vehicle,
    phi1: ArrayLike,
    phi2: ArrayLike,
    alpha_rad: ArrayLike,
    beta_rad: ArrayLike,
    brake_force1_n: ArrayLike,
    brake_force2_n: ArrayLike,
    speed_mps: ArrayLike,
) -> QuasiStatic:
    """Evaluate every state; inputs broadcast together, brake forces are F_μ = T_μ/r per track.

    Large inputs go through in blocks so that the temporaries stay in the CPU cache instead of
    faulting in fresh memory for every intermediate array (measured: about 2× at 10^6 states).
    """
    inputs = np.broadcast_arrays(
        phi1, phi2, alpha_rad, beta_rad, brake_force1_n, brake_force2_n, speed_mps
    )
    shape = inputs[0].shape
    flat = [np.asarray(x, dtype=np.float64).ravel() for x in inputs]
    n = flat[0].size
    if n <= _BLOCK:
        block = _evaluate_block(vehicle, *flat)
        return QuasiStatic(**{f: getattr(block, f).reshape(shape) for f in _FIELDS})
    out: dict[str, Any] = {}
    for start in range(0, n, _BLOCK):
        block = _evaluate_block(vehicle, *(x[start : start + _BLOCK] for x in flat))
        for f in _FIELDS:
            values = getattr(block, f)
            if f not in out:
                out[f] = np.empty(n, dtype=values.dtype)
            out[f][start : start + values.size] = values
    return QuasiStatic(**{f: out[f].reshape(shape) for f in _FIELDS})


def _evaluate_block(
    vehicle: Vehicle,
    p1: Array,
    p2: Array,
    a: Array,
    b: Array,
    fmu1: Array,
    fmu2: Array,
    v: Array,
) -> QuasiStatic:
    """Every Section 3 quantity for one block of flat state arrays."""
    loads = road_loads(vehicle, a, b)
    n1, n2 = loads.normal_load1, loads.normal_load2
    f_phi1, f_phi2 = ground.adhesion_limits(p1, p2, n1, n2)
    fb1, locked1 = longitudinal.ground_brake_force(fmu1, f_phi1)
    fb2, locked2 = longitudinal.ground_brake_force(fmu2, f_phi2)
    wind = longitudinal.wind_resistance(
        vehicle.air_density, vehicle.drag_coefficient, vehicle.frontal_area_m2, v
    )
    F1, F2 = turning.resultant_forces(fb1, fb2, loads.rolling, wind, loads.grade)

    B = vehicle.track_gauge_m
    towards2 = steering_resistance(vehicle, loads, 1.0)
    towards1 = steering_resistance(vehicle, loads, -1.0)
    yaw_acc = turning.yaw_acceleration(F1, F2, towards2[2], towards1[2], vehicle.yaw_inertia, B)
    # the resistance of the turn the vehicle takes, or of the brakes' moment while it keeps straight
    turn2 = np.where(yaw_acc != 0.0, yaw_acc > 0.0, F2 >= F1)
    lam, m_mu, m_total = (np.where(turn2, a, b) for a, b in zip(towards2, towards1, strict=True))
    radius = turning.instantaneous_radius(F1, F2, vehicle.mass_kg, yaw_acc)
    t_d = turning.transfer_torque(F1, F2, vehicle.mass_kg, yaw_acc, B, vehicle.wheel_radius_m)

    rollover, partial_contact = loads.rollover, loads.partial_contact
    lateral_sliding = loads.lateral_sliding
    x0, y0 = loads.x0, loads.y0
    out_of_range = rollover | partial_contact | lateral_sliding
    undefined_loads = rollover
    nan = np.nan

    def undefined_where(mask: Array, values: Array) -> Array:
        # most blocks are wholly inside the model's range: no copy for them
        return np.where(mask, nan, values) if mask.any() else values

    scale = np.maximum(np.abs(f_phi1), np.abs(f_phi2))
    both = np.abs(f_phi1 - f_phi2) <= _LOCK_TOLERANCE * scale
    lock_first = np.where(both, LOCK_BOTH, np.where(f_phi1 < f_phi2, LOCK_SIDE1, LOCK_SIDE2))

    return QuasiStatic(
        normal_load1=undefined_where(undefined_loads, n1),
        normal_load2=undefined_where(undefined_loads, n2),
        adhesion_limit1=undefined_where(undefined_loads, f_phi1),
        adhesion_limit2=undefined_where(undefined_loads, f_phi2),
        ground_brake1=undefined_where(undefined_loads, fb1),
        ground_brake2=undefined_where(undefined_loads, fb2),
        locked1=locked1 & ~undefined_loads,
        locked2=locked2 & ~undefined_loads,
        lock_first=lock_first,
        beta_critical=ground.critical_lateral_slope(
            p1, p2, vehicle.cg_height_m, B, vehicle.cg_lateral_offset_m
        ),
        x0=x0,
        y0=y0,
        lam=undefined_where(out_of_range, lam),
        steering_moment=undefined_where(out_of_range, m_mu),
        steering_moment_total=undefined_where(out_of_range, m_total),
        resultant1=undefined_where(undefined_loads, F1),
        resultant2=undefined_where(undefined_loads, F2),
        yaw_acceleration=undefined_where(out_of_range, yaw_acc),
        radius=undefined_where(out_of_range, radius),
        transfer_torque=undefined_where(out_of_range, t_d),
        lateral_sliding=lateral_sliding & ~rollover,
        partial_contact=partial_contact,
        rollover=rollover,
    )


_FIELDS = tuple(f.name for f in fields(QuasiStatic))


def evaluate(
    vehicle: Vehicle, road: Road, brake_force_n: tuple[float, float], speed_mps: float
) -> QuasiStatic:
    """`evaluate_states` for one road and one state (0-d arrays)."""
    return evaluate_states(
        vehicle,
        road.phi[0],
        road.phi[1],
        road.alpha,
        road.beta,
        brake_force_n[0],
        brake_force_n[1],
        speed_mps,
    )
