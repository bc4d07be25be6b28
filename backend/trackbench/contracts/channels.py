"""The recorded channels: one table, by name. A sample row is a `Sample`, built by keyword, so a
value can never land in another channel's column. Speeds in rpm, torques N·m, pressures MPa,
°C, as the names say.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

Chunk = npt.NDArray[np.float64]


class Sample(NamedTuple):
    """One recorded row, built by keyword: the recorded channels, in column order."""

    t_s: float
    step: float
    speed_rpm_left: float
    speed_rpm_right: float
    target_rpm_left: float
    target_rpm_right: float
    brake_torque_nm_left: float
    brake_torque_nm_right: float
    chamber_torque_nm: float
    transfer_torque_nm: float
    radius_m: float
    motor_cmd_nm_left: float
    motor_cmd_nm_right: float
    motor_torque_nm_left: float
    motor_torque_nm_right: float
    pressure_cmd_mpa_left: float
    pressure_cmd_mpa_right: float
    line_pressure_mpa_left: float
    line_pressure_mpa_right: float
    retarder_cmd_pct_left: float
    retarder_cmd_pct_right: float
    retarder_torque_nm_left: float
    retarder_torque_nm_right: float
    disc_temp_c_left: float
    disc_temp_c_right: float
    loop_us: float


#: Recorded channels, in column order.
CHANNELS: tuple[str, ...] = Sample._fields
COLUMN = {name: k for k, name in enumerate(CHANNELS)}
#: channels that measure the host, not the bench: the only ones in which two lockstep runs of
#: the same plan, settings and seed may differ (issue 11)
HOST_CHANNELS = ("loop_us",)
BENCH_COLUMNS = tuple(k for k, name in enumerate(CHANNELS) if name not in HOST_CHANNELS)
