"""The run queue: created runs waiting for their bench or any bench of their kind, in order
(service/scheduler.py starts them)."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, Response

from trackbench.api.deps import (
    Id,
    IdQuery,
    Launcher,
    Reader,
    SchedulerDep,
    StoreDep,
    audit,
    not_found,
)
from trackbench.api.errors import unprocessable
from trackbench.api.schemas import QueueEntryOut, QueueIn, QueueMoveIn, QueueOut
from trackbench.service.scheduler import MoveError, QueueError

router = APIRouter(prefix="/queue", tags=["queue"])


@router.get("", response_model=QueueOut)
def queue(_: Reader, queue: SchedulerDep, bench_id: IdQuery = None) -> QueueOut:
    """The queue in order, each entry with its estimated start; only the entries that may start
    on `bench_id`, if given."""
    items = [QueueEntryOut.model_validate(e) for e in queue.entries(bench_id)]
    return QueueOut(items=items)


@router.post("", response_model=QueueEntryOut, status_code=201, responses={409: {}})
def enqueue(body: QueueIn, who: Launcher, db: StoreDep, queue: SchedulerDep) -> QueueEntryOut:
    """Queue a created run at the end: it starts when its bench (or any bench of its kind) is
    free, its e-stop not latched and its checks pass."""
    try:
        entry_id = queue.add(body.run_id, who, body.any_bench)
    except KeyError:
        raise not_found("run", body.run_id) from None
    except PermissionError as exc:
        raise HTTPException(403, str(exc)) from None
    except QueueError as exc:
        if exc.status == 422:
            raise unprocessable("run_id", str(exc)) from None
        raise HTTPException(exc.status, str(exc)) from None
    audit(db, who.username, "queued", f"run {body.run_id}", any_bench=body.any_bench)
    return next(QueueEntryOut.model_validate(e) for e in queue.entries() if e["id"] == entry_id)


@router.patch("/{entry_id}", response_model=QueueOut, responses={403: {}})
def move(
    entry_id: Id, body: QueueMoveIn, who: Launcher, db: StoreDep, queue: SchedulerDep
) -> QueueOut:
    """Move an entry to a place in the queue. A technician moves their own entries past their
    own only; an admin moves any."""
    try:
        queue.move(entry_id, body.position, who)
    except KeyError:
        raise not_found("queue entry", entry_id) from None
    except MoveError as exc:
        raise HTTPException(403, f"Not moved: {exc}.") from None
    audit(db, who.username, "queue_moved", f"entry {entry_id}", position=body.position)
    return QueueOut(items=[QueueEntryOut.model_validate(e) for e in queue.entries()])


@router.delete("/{entry_id}", status_code=204, responses={403: {}})
def remove(entry_id: Id, who: Launcher, db: StoreDep, queue: SchedulerDep) -> Response:
    """Take an entry out of the queue; its run stays, created (launch or delete it)."""
    try:
        run_id = queue.remove(entry_id, who)
    except KeyError:
        raise not_found("queue entry", entry_id) from None
    except PermissionError as exc:
        raise HTTPException(403, str(exc)) from None
    audit(db, who.username, "queue_removed", f"entry {entry_id}", run_id=run_id)
    return Response(status_code=204)
