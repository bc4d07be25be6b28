"""Mixed inertia (physics.md §4, Fig. 22): flywheels carry what they can, the motor the rest.

The spindle balance T + M0 + T_m = J·dω/dt, asked to give the vehicle's deceleration
dω/dt = (T + R)/J_veh, fixes the motor torque:

    T_m = J·dω/dt − T − M0 = (J/J_veh − 1)·T + (J/J_veh)·R − M0

(signed, speed direction positive, braking torque negative; with R = 0 this is the paper's
T_m = (J/J_veh − 1)·T_bem − M0). Flywheels come in discrete steps, so `select_flywheels` picks the
engaged set whose motor torque has the smallest peak over a given stop.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from trackbench.arrays import Array
from trackbench.loadsim.plant import Bench
from trackbench.physics.ground import F
from trackbench.physics.validation import ParameterError, positive


def balance_torque(inertia_kgm2: F, acceleration_rad_s2: F, test_torque_nm: F, friction_nm: F) -> F:
    """T_m = J·dω/dt − T − M0: the motor torque that gives the spindle this acceleration (N·m).

    Floats in the loop, arrays offline (same formula).
    """
    return inertia_kgm2 * acceleration_rad_s2 - test_torque_nm - friction_nm


def mixed_inertia_torque(
    inertia_kgm2: F,
    vehicle_inertia_kgm2: F,
    test_torque_nm: F,
    friction_nm: F,
    resistance_nm: F = 0.0,
) -> F:
    """T_m = (J/J_veh − 1)·T + (J/J_veh)·R − M0 (N·m): the bench decelerates as the vehicle."""
    accel = (test_torque_nm + resistance_nm) / vehicle_inertia_kgm2
    return balance_torque(inertia_kgm2, accel, test_torque_nm, friction_nm)


@dataclass(frozen=True, slots=True)
class FlywheelChoice:
    """The chosen set and why: every candidate's inertia and the motor's peak torque with it."""

    engaged: tuple[bool, ...]
    inertia_kgm2: float
    peak_motor_torque_nm: float
    candidates: tuple[tuple[float, float], ...]  # (J, peak |T_m|), best first
    within_motor_limit: bool
    reason: str


def select_flywheels(
    bench: Bench,
    vehicle_inertia_kgm2: float,
    test_torque_nm: Array,
    resistance_nm: Array,
    friction_nm: Array,
) -> FlywheelChoice:
    """The engaged set minimising max |T_m| over a stop given as series of T, R and M0 (N·m).

    The series are the vehicle's stop (the bench follows it, so its friction is M0 at the
    vehicle's speed). Ties go to the set with fewer flywheels (less to spin up).
    """
    positive("vehicle_inertia_kgm2", vehicle_inertia_kgm2)
    t, r, m0 = (
        np.asarray(x, dtype=np.float64) for x in (test_torque_nm, resistance_nm, friction_nm)
    )
    if not (t.shape == r.shape == m0.shape and t.size > 0):
        raise ParameterError(
            "stop series", "three non-empty series of one length", (t.size, r.size)
        )
    scored = []
    for engaged in itertools.product((False, True), repeat=len(bench.flywheels_kgm2)):
        j = bench.inertia(engaged)
        peak = float(np.max(np.abs(mixed_inertia_torque(j, vehicle_inertia_kgm2, t, m0, r))))
        scored.append((peak, sum(engaged), j, engaged))
    scored.sort(key=lambda s: (s[0], s[1]))
    peak, _, j, engaged = scored[0]
    limit = bench.motor.torque_limit_nm
    names = [f"{w:g}" for w, on in zip(bench.flywheels_kgm2, engaged, strict=True) if on] or [
        "none"
    ]
    runner_up = (
        f"; next best J = {scored[1][2]:g} kg·m² needs {scored[1][0]:.0f} N·m"
        if len(scored) > 1
        else ""
    )
    reason = (
        f"flywheels {' + '.join(names)} kg·m² give J = {j:g} kg·m² "
        f"({j / vehicle_inertia_kgm2 - 1.0:+.1%} of the vehicle's {vehicle_inertia_kgm2:.1f}): "
        f"the motor's peak torque over the stop is {peak:.0f} N·m, the least of "
        f"{len(scored)} sets{runner_up}"
        + ("" if peak <= limit else f"; it exceeds the motor's {limit:g} N·m limit")
    )
    return FlywheelChoice(
        engaged=engaged,
        inertia_kgm2=j,
        peak_motor_torque_nm=peak,
        candidates=tuple((s[2], s[0]) for s in scored),
        within_motor_limit=peak <= limit,
        reason=reason,
    )
