"""A step in T_d on the two-spindle plant: how the shaft's closed loop answers (issue 14).

The plant is `AxleBench` with ideal sensors and a quiet chamber meter, at 120 rad/s with every
flywheel engaged; the loop (`AxleLoop`, variant d) runs on the shaft it identified there first,
as a run's spin-up does. At STEP_AT the right brake takes 2·STEP_NM more: T_d/i_r steps by
STEP_NM. The response is the shaft torque's deviation from where it settles, over the step.
"""

from __future__ import annotations

import numpy as np

from trackbench.arrays import Array
from trackbench.loadsim import axle_loop
from trackbench.loadsim.axle import Axle, AxleBench
from trackbench.loadsim.plant import Bench, Sensors
from trackbench.loadsim.shaft_identification import identify_offline
from trackbench.physics import TABLE2_ROADS, Vehicle

STEP_NM = 200.0  # the step in T_d/i_r: 400 N·m more brake on the right
BRAKE_NM = 1000.0  # both brakes before it, well inside adhesion (no side saturates)
STEP_AT = 200  # periods of steady braking before the step
AFTER = 400  # periods of the response: the slowest placed pole has decayed to < 1 % by then
SETTLED = 100  # then this many more, whose mean is where it settles
INERTIA_KGM2 = 97.5  # each side, every flywheel engaged
SPEED_RAD_S = 120.0
QUIET = Bench(sensors=Sensors.ideal())  # no sensor noise: the response is the loop's alone
PERIOD_S = QUIET.period_s  # the response's sampling


def shaft_step(axle: Axle) -> Array:
    """(T_s − T_s,settled)/STEP_NM from the step's period on (−1 at first, 0 once settled):
    AFTER samples, on a plant whose shaft is `axle`."""
    quiet, j = QUIET, INERTIA_KGM2
    rig = AxleBench.at_speed(quiet, axle, (j, j), SPEED_RAD_S)
    fit, _, _ = identify_offline(rig, j / 2, axle_loop.SHAFT_MODEL)
    rig = AxleBench.at_speed(quiet, axle, (j, j), SPEED_RAD_S)
    loop = axle_loop.AxleLoop(
        Vehicle(),
        TABLE2_ROADS["horizontal"],
        quiet,
        "d",
        SPEED_RAD_S,
        quiet.period_s,
        j,
        fit.axle(axle_loop.SHAFT_MODEL),
    )
    carried = []
    for k in range(STEP_AT + AFTER + SETTLED):
        brakes = (-BRAKE_NM, -BRAKE_NM - (2.0 * STEP_NM if k >= STEP_AT else 0.0))
        rig.sense(*brakes)
        left, right = rig.left, rig.right
        u = loop.step(
            left.measured_torque,
            right.measured_torque,
            left.measured_speed,
            right.measured_speed,
            rig.shaft.measured_torque_nm,
        )
        carried.append(rig.shaft.torque_nm)
        rig.step(*u, *brakes)
    torque = np.asarray(carried)
    settled = float(np.mean(torque[-SETTLED:]))
    return (torque[STEP_AT : STEP_AT + AFTER] - settled) / STEP_NM


def free_response(response: Array) -> Array:
    """The step's response once the loop's inputs hold still again: after the brakes' trend
    window (axle_loop.TREND_SAMPLES) and the command's n + 2 = 3 periods on this plant. Its
    modes are the closed loop's own; within the window the trend's finite fit shapes the
    response, a transient no sum of damped exponentials draws (fitted whole, it read spurious
    modes of ζ ≈ 0.1 near the Nyquist frequency)."""
    return response[axle_loop.TREND_SAMPLES + 3 :]


def overshoot(response: Array) -> float:
    """How far past where it settles the shaft torque goes, a fraction of the step."""
    return max(float(np.max(response)), 0.0)
