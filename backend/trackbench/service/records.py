"""A stored run as the analysis modules read it (analysis.record.RunRecord)."""

from __future__ import annotations

from datetime import datetime

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from trackbench.analysis.record import ALARM_FIELDS, RunRecord
from trackbench.contracts.channels import CHANNELS
from trackbench.store.models import AlarmRow, BenchRow, EventRow, Run, VehicleVersion
from trackbench.store.samples import read_samples


def _iso(at: datetime | None) -> str | None:
    return at.isoformat() if at is not None else None


def events_of(session: Session, run_id: int) -> list[dict[str, object]]:
    rows = session.scalars(
        select(EventRow).where(EventRow.run_id == run_id).order_by(EventRow.t_s, EventRow.id)
    )
    return [
        {"t_s": e.t_s, "kind": e.kind, "cause": e.cause, "detail": e.detail, "value": e.value}
        for e in rows
    ]


def load_record(session: Session, run: Run, samples: bool = True) -> RunRecord:
    """The run as a RunRecord; without its samples (none read) if not `samples`."""
    bench = session.get(BenchRow, run.bench_id)
    vehicle = session.get(VehicleVersion, run.vehicle_id)
    return RunRecord(
        run_id=run.id,
        plan_name=run.plan_name,
        plan=run.plan,
        vehicle={
            "name": vehicle.name if vehicle else "?",
            "version": vehicle.version if vehicle else 0,
            "parameters": vehicle.parameters if vehicle else {},
        },
        bench={"name": bench.name if bench else "?", "axle": bench.axle if bench else "?"},
        settings={**run.settings, "kind": run.kind},
        status=run.status,
        operator=run.operator,
        created_at=run.created_at.isoformat(),
        started_at=_iso(run.started_at),
        ended_at=_iso(run.ended_at),
        results=run.results or [],
        events=events_of(session, run.id),
        summary=run.summary or {},
        data=read_samples(session, run.id) if samples else np.empty((0, len(CHANNELS))),
        alarms=alarms_of(session, run.id),
    )


def alarms_of(session: Session, run_id: int) -> list[dict[str, object]]:
    rows = session.scalars(
        select(AlarmRow).where(AlarmRow.run_id == run_id).order_by(AlarmRow.start_t_s, AlarmRow.id)
    )
    return [
        {key: _iso(v) if isinstance(v := getattr(a, key), datetime) else v for key in ALARM_FIELDS}
        for a in rows
    ]
