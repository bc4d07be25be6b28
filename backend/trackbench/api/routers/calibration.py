"""Bench sensor calibration (issue 18): each sensor's records, its state now ("calibrate soon"
at 90 % of its interval, "overdue" after), and new records; the gain and offset of the newest
apply to the raw readings of the bench's next run."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from sqlalchemy import select

from trackbench.api.deps import Id, Launcher, Reader, StoreDep, audit, not_found
from trackbench.api.errors import unprocessable
from trackbench.api.schemas import CalibrationIn
from trackbench.service.calibration import states
from trackbench.store.models import BenchRow, CalibrationRow

router = APIRouter(prefix="/benches", tags=["calibration"])


def _record(row: CalibrationRow) -> dict[str, Any]:
    return {
        "id": row.id,
        "sensor": row.sensor,
        "calibrated_at": row.calibrated_at,
        "due_at": row.due_at,
        "certificate": row.certificate,
        "by": row.by,
        "gain": row.gain,
        "offset": row.offset,
    }


@router.get("/{bench_id}/calibration")
def calibration(bench_id: Id, _: Reader, db: StoreDep) -> dict[str, Any]:
    """Per sensor its state and newest record; every record, newest first."""
    with db.session() as s:
        if s.get(BenchRow, bench_id) is None:
            raise not_found("bench", bench_id)
        history = s.scalars(
            select(CalibrationRow)
            .where(CalibrationRow.bench_id == bench_id)
            .order_by(CalibrationRow.calibrated_at.desc(), CalibrationRow.id.desc())
        )
        return {"sensors": states(s, bench_id), "records": [_record(r) for r in history]}


@router.post("/{bench_id}/calibration", status_code=201)
def add_calibration(
    bench_id: Id, body: CalibrationIn, who: Launcher, db: StoreDep
) -> dict[str, Any]:
    """A sensor's new calibration (technician, admin; audited), by the caller."""
    if body.due_at <= body.calibrated_at:
        raise unprocessable("due_at", "after calibrated_at")
    with db.session() as s:
        if s.get(BenchRow, bench_id) is None:
            raise not_found("bench", bench_id)
        row = CalibrationRow(bench_id=bench_id, by=who.username, **body.model_dump())
        s.add(row)
        s.flush()
        out = _record(row)
    audit(db, who.username, "calibration", f"bench {bench_id}", sensor=body.sensor)
    return out
