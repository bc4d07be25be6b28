"""The paper's Figs. 26–28 from a run's recorded channels (issue 14; docs/bench.md, "The
chamber torque meter and the paper's Fig. 26").

- Fig. 26: the sum of the two end (brake) torques beside twice the chamber torque. The paper
  finds the sum "has a double relationship" with the chamber torque: its meter carries one
  brake's whole torque. On the two-spindle bench, a loading motor on each spindle, the axle
  carries only what one side passes to the other, ≈ T_d; the view shows both, so the difference
  of the layouts is seen, not assumed.
- Fig. 27: the difference of the end torques, the retarder torques and the spindle speed, with
  the speed's three blending stages (retarder alone above 1000 rpm, both, mechanical alone below
  500 rpm: the paper's Section 5.3).
- Fig. 28: the turning radius R and the transfer torque T_d over time.

Pure functions of the recorded array: columns per contracts.channels.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from trackbench.arrays import Array
from trackbench.contracts.channels import COLUMN
from trackbench.physics.brakes import BrakeSystem


def column(data: Array, name: str) -> Array:
    return np.asarray(data[:, COLUMN[name]], dtype=np.float64)


def end_torques(data: Array) -> tuple[Array, Array]:
    """(T_L + T_R, 2·T_chamber): Fig. 26's two series (N·m)."""
    total = column(data, "brake_torque_nm_left") + column(data, "brake_torque_nm_right")
    return total, 2.0 * column(data, "chamber_torque_nm")


def end_torque_difference(data: Array) -> Array:
    """T_L − T_R (N·m): Fig. 27's torque."""
    return column(data, "brake_torque_nm_left") - column(data, "brake_torque_nm_right")


def blending_stage(speed_rpm: Array, brakes: BrakeSystem) -> npt.NDArray[np.int8]:
    """Per sample the paper's stage: 1 retarder alone, 2 both, 3 mechanical alone (Fig. 27);
    0 where there is no speed (a target not yet recorded: NaN)."""
    n = np.abs(speed_rpm)
    stage = np.full(n.shape, 2, dtype=np.int8)
    stage[n > brakes.retarder_only_above_rpm] = 1
    stage[n < brakes.mechanical_only_below_rpm] = 3
    stage[~np.isfinite(n)] = 0
    return stage


def stage_changes(t_s: Array, stage: npt.NDArray[np.int8]) -> list[tuple[float, int]]:
    """(time, stage entered) wherever the stage changes: where Fig. 27 draws its lines."""
    changed = np.flatnonzero(np.diff(stage)) + 1
    return [(float(t_s[k]), int(stage[k])) for k in changed]
