"""The recorded channels: one table, by name. A sample row is a `Sample`, built by keyword, so a
value can never land in another channel's column. Speeds in rpm, torques N·m, pressures MPa,
°C, as the names say.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
import numpy.typing as npt

Chunk = npt.NDArray[np.float64]

#: Recorded channels, in column order.
CHANNELS: tuple[str, ...] = (
    "t_s",
    "step",
    "speed_rpm_left",
    "speed_rpm_right",
    "target_rpm_left",
    "target_rpm_right",
    "brake_torque_nm_left",
    "brake_torque_nm_right",
    "chamber_torque_nm",
    "transfer_torque_nm",
    "radius_m",
    "motor_cmd_nm_left",
    "motor_cmd_nm_right",
    "motor_torque_nm_left",
    "motor_torque_nm_right",
    "pressure_cmd_mpa_left",
    "pressure_cmd_mpa_right",
    "line_pressure_mpa_left",
    "line_pressure_mpa_right",
    "retarder_cmd_pct_left",
    "retarder_cmd_pct_right",
    "retarder_torque_nm_left",
    "retarder_torque_nm_right",
    "disc_temp_c_left",
    "disc_temp_c_right",
    "loop_us",
)
COLUMN = {name: k for k, name in enumerate(CHANNELS)}
#: channels that measure the host, not the bench: the only ones in which two lockstep runs of
#: the same plan, settings and seed may differ (issue 11)
HOST_CHANNELS = ("loop_us",)
BENCH_COLUMNS = tuple(k for k, name in enumerate(CHANNELS) if name not in HOST_CHANNELS)

#: one recorded row: `Sample(t_s=…, step=…, …)`, a tuple in CHANNELS order
Sample = namedtuple("Sample", CHANNELS)  # type: ignore[misc]
