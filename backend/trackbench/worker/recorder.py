"""Every sample of the loop into a preallocated buffer, handed on in chunks.

Two buffers of `chunk_samples` rows alternate: the loop writes one while the consumer (a queue to
the parent process, later the store) takes the other, so recording allocates nothing per period.
The sink gets a view of the buffer: it must copy or serialise it before the next chunk is full.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

Chunk = npt.NDArray[np.float64]

#: Recorded channels, in column order. Speeds in rpm, torques N·m, pressures MPa, °C.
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


class Recorder:
    """`record(row)` each period; full chunks go to `sink`; `flush()` sends the partial last one."""

    def __init__(self, sink: Callable[[Chunk], None], chunk_samples: int = 1000) -> None:
        self._buffers = [np.empty((chunk_samples, len(CHANNELS))) for _ in range(2)]
        self._active = 0
        self._row = 0
        self._sink = sink
        self.samples = 0

    def record(self, row: tuple[float, ...]) -> None:
        buffer = self._buffers[self._active]
        buffer[self._row] = row
        self._row += 1
        self.samples += 1
        if self._row == buffer.shape[0]:
            self._hand_on()

    def flush(self) -> None:
        if self._row:
            self._hand_on()

    def _hand_on(self) -> None:
        self._sink(self._buffers[self._active][: self._row])
        self._active ^= 1
        self._row = 0
