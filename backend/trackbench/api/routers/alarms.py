"""Alarms (issue 18): every warning and critical alarm of the benches' runs with its channel,
value, limit, start, end and acknowledgement; a critical one holds its bench's next launch
until someone acknowledges it."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Query
from sqlalchemy import ColumnElement, func, select

from trackbench.api.deps import Id, IdQuery, Launcher, Reader, StoreDep, WhenQuery, audit, not_found
from trackbench.api.schemas import AckIn, AlarmList, AlarmOut
from trackbench.service.alarms import AcknowledgedError, acknowledge
from trackbench.store.models import AlarmRow

router = APIRouter(prefix="/alarms", tags=["alarms"])


@router.get("", response_model=AlarmList)
def alarms(
    _: Reader,
    db: StoreDep,
    bench_id: IdQuery = None,
    run_id: IdQuery = None,
    state: Annotated[str | None, Query(pattern="^(active|ended)$")] = None,
    ack: Annotated[str | None, Query(pattern="^(acknowledged|unacknowledged)$")] = None,
    level: Annotated[str | None, Query(pattern="^(warning|critical)$")] = None,
    since: WhenQuery = None,
    until: WhenQuery = None,
    limit: Annotated[int, Query(ge=1, le=500)] = 100,
    offset: Annotated[int, Query(ge=0, le=10_000_000)] = 0,
) -> AlarmList:
    """Alarms newest first, filtered (`since` inclusive, `until` exclusive, on their start);
    `total` counts every match."""
    where: list[ColumnElement[bool]] = [
        column == value
        for column, value in (
            (AlarmRow.bench_id, bench_id),
            (AlarmRow.run_id, run_id),
            (AlarmRow.level, level),
        )
        if value is not None
    ]
    if state is not None:
        where.append(
            AlarmRow.end_t_s.is_(None) if state == "active" else AlarmRow.end_t_s.is_not(None)
        )
    if ack is not None:
        acked = AlarmRow.acked_at.is_not(None)
        where.append(acked if ack == "acknowledged" else AlarmRow.acked_at.is_(None))
    if since is not None:
        where.append(AlarmRow.started_at >= since)
    if until is not None:
        where.append(AlarmRow.started_at < until)
    with db.session() as s:
        total = s.scalar(select(func.count()).select_from(AlarmRow).where(*where)) or 0
        page = (
            select(AlarmRow)
            .where(*where)
            .order_by(AlarmRow.started_at.desc(), AlarmRow.id.desc())
            .limit(limit)
            .offset(offset)
        )
        items = [AlarmOut.model_validate(row) for row in s.scalars(page)]
    return AlarmList(items=items, total=total, limit=limit, offset=offset)


@router.post("/{alarm_id}/ack", response_model=AlarmOut, responses={409: {}})
def ack(alarm_id: Id, body: AckIn, who: Launcher, db: StoreDep) -> AlarmOut:
    """Acknowledge an alarm with a comment (technician, admin; audited): who and when are kept
    with it. A critical alarm must be acknowledged before its bench's next launch."""
    try:
        with db.session() as s:
            out = AlarmOut.model_validate(acknowledge(s, alarm_id, who.username, body.comment))
    except KeyError:
        raise not_found("alarm", alarm_id) from None
    except AcknowledgedError as exc:
        raise HTTPException(409, str(exc)) from None
    audit(db, who.username, "alarm_ack", f"alarm {alarm_id}", comment=body.comment)
    return out
