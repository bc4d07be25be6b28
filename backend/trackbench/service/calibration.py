"""Each bench sensor's calibration as the service holds it (issue 18): the newest record per
sensor, its state now (contracts/calibration.py), the gains the loop applies, and the sensors
that refuse a launch (overdue)."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from trackbench.contracts.calibration import SENSORS, state
from trackbench.store.models import CalibrationRow


def newest(s: Session, bench_id: int) -> dict[str, CalibrationRow | None]:
    """Per sensor, its newest calibration (None: never calibrated)."""
    rows = s.scalars(
        select(CalibrationRow)
        .where(CalibrationRow.bench_id == bench_id)
        .order_by(CalibrationRow.calibrated_at, CalibrationRow.id)
    )
    found: dict[str, CalibrationRow | None] = dict.fromkeys(SENSORS)
    for row in rows:  # ascending: the last one of a sensor is its newest
        found[row.sensor] = row
    return found


def states(s: Session, bench_id: int) -> dict[str, dict[str, Any]]:
    """Per sensor, its state now with the record behind it, as JSON (the bench's status, the
    run's settings at launch: the report's calibration state)."""
    now = datetime.now(UTC)
    out: dict[str, dict[str, Any]] = {}
    for sensor, row in newest(s, bench_id).items():
        if row is None:
            out[sensor] = {"state": state(None, None, now)}
            continue
        out[sensor] = {
            "state": state(row.calibrated_at, row.due_at, now),
            "calibrated_at": row.calibrated_at.isoformat(),
            "due_at": row.due_at.isoformat(),
            "certificate": row.certificate,
            "by": row.by,
            "gain": row.gain,
            "offset": row.offset,
        }
    return out


def gains(current: dict[str, dict[str, Any]]) -> list[list[Any]]:
    """[field, gain, offset] of each calibrated sensor: what the loop applies."""
    return [
        [SENSORS[sensor], entry["gain"], entry["offset"]]
        for sensor, entry in current.items()
        if "gain" in entry
    ]


def overdue_sentence(bench_name: str, current: dict[str, dict[str, Any]]) -> str:
    """Why a launch is refused ("" when no sensor is overdue)."""
    late = [
        f"{sensor} (due {entry['due_at'][:10]}, certificate {entry['certificate']})"
        for sensor, entry in current.items()
        if entry["state"] == "overdue"
    ]
    if not late:
        return ""
    return (
        f"bench {bench_name}: overdue for calibration: {', '.join(late)}; calibrate it, or an "
        "admin launches with a reason (calibration_override)"
    )
