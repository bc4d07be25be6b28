"""The store's queries that more than one caller needs: the run list, the restart clean-up, and
appending a chunk of samples."""

from __future__ import annotations

from datetime import datetime

import numpy as np
from sqlalchemy import ColumnElement, func, select, update
from sqlalchemy.orm import Session

from trackbench.store.models import ChunkRow, EventRow, Run, utcnow
from trackbench.store.samples import chunk_row


def list_runs(
    session: Session,
    *,
    status: str | None = None,
    bench_id: int | None = None,
    road: str | None = None,
    verdict: str | None = None,
    operator: str | None = None,
    since: datetime | None = None,
    until: datetime | None = None,
    kind: str | None = None,
    limit: int = 50,
    offset: int = 0,
) -> tuple[list[Run], int]:
    """One page of runs, newest first, and how many match in all.

    `since` is inclusive, `until` exclusive. The order (created_at, id) is what the
    `ix_runs_*_created` indexes hold (SQLite indexes end in the rowid, which is `id`), so a page
    reads the index backwards and stops after `offset + limit` rows, with no sort.
    """
    where: list[ColumnElement[bool]] = [
        column == value
        for column, value in (
            (Run.status, status),
            (Run.bench_id, bench_id),
            (Run.verdict, verdict),
            (Run.operator, operator),
            (Run.kind, kind),
        )
        if value is not None
    ]
    if road is not None:
        where.append(Run.roads.like(f"%,{_escape_like(road)},%", escape="\\"))
    if since is not None:
        where.append(Run.created_at >= since)
    if until is not None:
        where.append(Run.created_at < until)
    total = session.scalar(select(func.count()).select_from(Run).where(*where)) or 0
    page = (
        select(Run)
        .where(*where)
        .order_by(Run.created_at.desc(), Run.id.desc())
        .limit(limit)
        .offset(offset)
    )
    return list(session.scalars(page)), total


def _escape_like(text: str) -> str:
    """A road name is matched literally, `_` included (`%` and `_` are LIKE wildcards)."""
    return text.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_")


def mark_interrupted(session: Session, detail: str) -> list[int]:
    """At service start: runs still starting or running were cut off by a crash or stop of the
    service.

    Each becomes "interrupted" with a "service" event at its last stored sample; its chunks
    stay, so what was recorded can still be read and reported.
    """
    now = utcnow()
    running = Run.status.in_(("starting", "running"))
    runs = list(session.scalars(select(Run).where(running).order_by(Run.id)))
    for run in runs:
        last_t = session.scalar(
            select(ChunkRow.t1_s)
            .where(ChunkRow.run_id == run.id)
            .order_by(ChunkRow.seq.desc())
            .limit(1)
        )
        run.status = "interrupted"
        run.ended_at = now
        session.add(
            EventRow(
                run_id=run.id,
                t_s=last_t if last_t is not None else 0.0,
                kind="service",
                cause="interrupted",
                detail=detail,
            )
        )
    session.flush()
    return [run.id for run in runs]


def append_chunk(session: Session, run_id: int, seq: int, rows: np.ndarray) -> ChunkRow:
    """Store one chunk and count its samples on the run in the same transaction, so the run's
    `samples` always equals what its committed chunks hold."""
    chunk = chunk_row(run_id, seq, rows)
    session.add(chunk)
    session.execute(
        update(Run).where(Run.id == run_id).values(samples=Run.samples + int(rows.shape[0]))
    )
    return chunk
