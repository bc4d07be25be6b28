"""Sensor calibration (issue 18): which sensors a bench has, what a calibration's gain and
offset do to a raw reading, and when a calibration is due.

A reading is `gain · raw + offset` (the certificate's straight-line fit). A calibration is
"calibrate soon" once `SOON_FRACTION` of its interval has passed and "overdue" after its due
date; a sensor with no record is "not calibrated" (flagged, never blocking: a twin has no
certificates). Only an overdue sensor refuses a launch, unless an admin overrides it.
"""

from __future__ import annotations

from datetime import datetime
from typing import Literal

# sensor → the loop's Measurements field it feeds (worker/link.py)
SENSORS = {
    "speed_left": "speed_rpm_left",
    "speed_right": "speed_rpm_right",
    "brake_torque_left": "brake_torque_nm_left",
    "brake_torque_right": "brake_torque_nm_right",
    "chamber_torque": "chamber_torque_nm",
    "pressure_left": "line_pressure_mpa_left",
    "pressure_right": "line_pressure_mpa_right",
    "temperature_left": "disc_temp_c_left",
    "temperature_right": "disc_temp_c_right",
}
# assumption: a lab's recall reminder; 90 % of a 12-month interval leaves five weeks to book it
SOON_FRACTION = 0.9
State = Literal["ok", "calibrate soon", "overdue", "not calibrated"]


def state(calibrated_at: datetime | None, due_at: datetime | None, now: datetime) -> State:
    """A sensor's state at `now` from its newest calibration (None: there is none)."""
    if calibrated_at is None or due_at is None:
        return "not calibrated"
    if now >= due_at:
        return "overdue"
    elapsed = (now - calibrated_at) / (due_at - calibrated_at)
    return "calibrate soon" if elapsed >= SOON_FRACTION else "ok"
