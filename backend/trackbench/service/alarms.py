"""Alarm records (issue 18): made from a run's alarm events as its follower stores them, closed
when the channel is back, a higher level replaces them or the run ends; acknowledged by an
operator with a comment. A critical alarm left unacknowledged holds its bench: no launch, and
no queued run starts, until someone has looked at what happened (`blocking`).
"""

from __future__ import annotations

from collections.abc import Iterable
from datetime import UTC, datetime

from sqlalchemy import select
from sqlalchemy.orm import Session

from trackbench.contracts.events import Event, EventKind
from trackbench.store.models import AlarmRow
from trackbench.worker.safety import CRITICAL, LEVEL_NAMES, Limit, alarm_level


def record(
    s: Session, run_id: int, bench_id: int, events: Iterable[Event], limits: tuple[Limit, ...]
) -> None:
    """Open and close the run's alarm records for its new alarm events (in `s`'s
    transaction, with the events themselves)."""
    by_name = {lim.name: lim for lim in limits}
    for event in events:
        parsed = alarm_level(event.detail) if event.kind == EventKind.ALARM else None
        limit = by_name.get(str(event.cause))
        if parsed is None or limit is None:
            continue
        side, level = parsed
        close(s, run_id, event.t_s, name=limit.name, side=side)
        if level == LEVEL_NAMES[0]:
            continue
        s.add(
            AlarmRow(
                bench_id=bench_id,
                run_id=run_id,
                name=limit.name,
                channel=f"{limit.channel}_{side}",
                level=level,
                value=event.value,
                bound=limit.critical if level == LEVEL_NAMES[CRITICAL] else limit.warning,
                unit=limit.unit,
                start_t_s=event.t_s,
            )
        )
        s.flush()  # the next event of the batch closes what this one opened


def close(s: Session, run_id: int, t_s: float, name: str = "", side: str = "") -> None:
    """End the run's open alarms (of limit `name` on `side`, if given) at run time `t_s`."""
    now = datetime.now(UTC)
    for row in s.scalars(
        select(AlarmRow).where(AlarmRow.run_id == run_id, AlarmRow.end_t_s.is_(None))
    ):
        if (not name or row.name == name) and (not side or row.channel.endswith(f"_{side}")):
            row.end_t_s, row.ended_at = t_s, now


def blocking(s: Session, bench_id: int) -> AlarmRow | None:
    """The bench's oldest critical alarm nobody has acknowledged."""
    return s.scalar(
        select(AlarmRow)
        .where(
            AlarmRow.bench_id == bench_id,
            AlarmRow.level == LEVEL_NAMES[CRITICAL],
            AlarmRow.acked_at.is_(None),
        )
        .order_by(AlarmRow.started_at, AlarmRow.id)
        .limit(1)
    )


def blocking_sentence(bench_name: str, alarm: AlarmRow) -> str:
    return (
        f"bench {bench_name} has a critical alarm nobody has acknowledged: {alarm.name} "
        f"({alarm.channel} beyond {alarm.bound:g} {alarm.unit}) at "
        f"{alarm.start_t_s:.2f} s of run {alarm.run_id}; acknowledge it first: "
        f"POST /api/v1/alarms/{alarm.id}/ack"
    )


class AcknowledgedError(Exception):
    """The alarm was acknowledged before: by whom, when (a 409)."""


def acknowledge(s: Session, alarm_id: int, by: str, comment: str) -> AlarmRow:
    """Mark the alarm seen, by `by` with `comment`. KeyError: no such alarm."""
    alarm = s.get(AlarmRow, alarm_id)
    if alarm is None:
        raise KeyError(alarm_id)
    if alarm.acked_at is not None:
        raise AcknowledgedError(
            f"alarm {alarm_id} was acknowledged by {alarm.acked_by} at "
            f"{alarm.acked_at:%Y-%m-%d %H:%M:%S} UTC"
        )
    alarm.acked_by, alarm.acked_at, alarm.ack_comment = by, datetime.now(UTC), comment
    return alarm
