"""Resultant track forces, instantaneous radius R and transfer torque T_d (physics.md Section 3).

Floats or numpy arrays, SI units. Forces are magnitudes, positive when retarding. R is signed:
positive for a turn towards side 2 (the high-adhesion side), infinite when the vehicle keeps
straight. Derivation and the erratum in T_d (B/(4R), not B/(2R)): docs/model.md.
"""

from __future__ import annotations

import numpy as np

from trackbench.physics.ground import F


def resultant_forces(
    ground_brake1_n: F, ground_brake2_n: F, rolling_n: F, wind_n: F, grade_n: F
) -> tuple[F, F]:
    """F_i = F_bi + F_f/2 + F_w/2 + G·sinα/2: each track carries half of every resistance."""
    shared = 0.5 * (rolling_n + wind_n + grade_n)
    return ground_brake1_n + shared, ground_brake2_n + shared


def yaw_acceleration(
    F1: F,
    F2: F,
    resistance_side2_nm: F,
    resistance_side1_nm: F,
    yaw_inertia_kgm2: F,
    track_gauge_m: F,
) -> F:
    """ψ̈ of a vehicle not yet turning: J·ψ̈ = M_z − s·M_s towards the side s whose drive
    s·M_z − M_s is positive (the larger, if both are), zero while neither is; M_z = (F2 − F1)·B/2.

    M_s is the net steering resistance M_μβ of a turn towards s (s = +1: side 2). On a combined
    slope it can be negative: gravity's lateral pull about the turning centre outweighs the
    ground's resistance (−566 N·m towards side 1 at α = β = 10° for Table 1's vehicle), and the
    vehicle yaws towards s with no brake moment at all, or against a small one.
    """
    yaw_moment = 0.5 * (F2 - F1) * track_gauge_m
    drive2 = yaw_moment - resistance_side2_nm
    drive1 = -yaw_moment - resistance_side1_nm
    toward2 = np.maximum(drive2, 0.0)
    toward1 = np.maximum(drive1, 0.0)
    return np.where(drive2 >= drive1, toward2, -toward1) / yaw_inertia_kgm2


def instantaneous_radius(F1: F, F2: F, mass_kg: F, yaw_acceleration_rad_s2: F) -> F:
    """R = a/ψ̈ = J·(F1 + F2) / (m·((F2 − F1)·B/2 − M)); infinite when ψ̈ = 0."""
    deceleration = (F1 + F2) / mass_kg
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(
            yaw_acceleration_rad_s2 == 0.0, np.inf, deceleration / yaw_acceleration_rad_s2
        )


def transfer_torque(
    F1: F, F2: F, mass_kg: F, yaw_acceleration_rad_s2: F, track_gauge_m: F, wheel_radius_m: F
) -> F:
    """T_d = r·((F2 − F1)/2 − B·(F1 + F2)/(4R)) = r·((F2 − F1)/2 − m·B·ψ̈/4).

    From F1 + F_d = ½·m·a1, a1 = a − ψ̈·B/2 (track 1 is outer in a turn towards side 2):
    F_d = (F2 − F1)/2 − m·B·ψ̈/4. The second form needs no division and holds at R = ∞.
    """
    coupling = 0.5 * (F2 - F1) - 0.25 * mass_kg * track_gauge_m * yaw_acceleration_rad_s2
    return wheel_radius_m * coupling
