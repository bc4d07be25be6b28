"""Runs: create, list, launch, dry run, hold and resume, abort, e-stop, delete, status with
progress (their samples, reports and exports: run_data.py)."""

from __future__ import annotations

from typing import Annotated, Any, TypeVar, cast

from fastapi import APIRouter, HTTPException, Query, Response
from sqlalchemy import CursorResult, delete

from trackbench.api.deps import (
    Anyone,
    Id,
    IdQuery,
    Launcher,
    ManagerDep,
    Reader,
    StoreDep,
    WhenQuery,
    audit,
    get_run,
    not_found,
)
from trackbench.api.errors import unprocessable
from trackbench.api.schemas import (
    LaunchIn,
    Progress,
    RunDetail,
    RunIn,
    RunList,
    RunOut,
    StopOrder,
)
from trackbench.contracts.verdict import Verdict
from trackbench.service.accounts import Principal
from trackbench.service.manager import RunManager
from trackbench.service.run_requests import FieldError, RunRequest, dry_run_of, new_run
from trackbench.store.db import Store
from trackbench.store.models import RUN_KINDS, RUN_STATUSES, Run
from trackbench.store.queries import list_runs

router = APIRouter(prefix="/runs", tags=["runs"])
Out = TypeVar("Out", bound=RunOut)


def _run_out(run: Run, runs: RunManager, cls: type[Out] = RunOut) -> Out:  # type: ignore[assignment]
    """The run as stored, with a running run's samples and progress as its follower has them."""
    out = cls.model_validate(run)
    active = runs.active(run.id)
    if active is None:
        return out
    progress = Progress.model_validate(active.progress())
    return out.model_copy(update={"samples": active.samples, "progress": progress})


@router.post("", response_model=RunDetail, status_code=201)
def create_run(body: RunIn, who: Launcher, db: StoreDep, runs: ManagerDep) -> RunDetail:
    """A run configured and stored (status "created"); `launch` starts it."""
    try:
        with db.session() as s:
            run = new_run(s, RunRequest(**body.model_dump()), who.username, runs)
            out = _run_out(run, runs, RunDetail)
    except FieldError as exc:
        raise unprocessable(exc.field, exc.reason) from None
    audit(
        db, who.username, "run_created", f"run {out.id}", plan=out.plan_name, dry_run=body.dry_run
    )
    return out


@router.get("", response_model=RunList)
def runs_list(
    _: Reader,
    db: StoreDep,
    runs: ManagerDep,
    status: Annotated[str | None, Query(pattern="^(" + "|".join(RUN_STATUSES) + ")$")] = None,
    bench_id: IdQuery = None,
    road: Annotated[
        str | None, Query(pattern="^(horizontal|longitudinal|lateral|combined)$")
    ] = None,
    verdict: Annotated[Verdict | None, Query()] = None,
    operator: Annotated[str | None, Query(max_length=64)] = None,
    kind: Annotated[str | None, Query(pattern="^(" + "|".join(RUN_KINDS) + ")$")] = None,
    since: WhenQuery = None,
    until: WhenQuery = None,
    limit: Annotated[int, Query(ge=1, le=500)] = 50,
    offset: Annotated[int, Query(ge=0, le=10_000_000)] = 0,
) -> RunList:
    """Runs newest first, filtered; `total` counts every match."""
    with db.session() as s:
        rows, total = list_runs(
            s,
            status=status,
            bench_id=bench_id,
            road=road,
            verdict=verdict,
            operator=operator,
            kind=kind,
            since=since,
            until=until,
            limit=limit,
            offset=offset,
        )
        items: list[RunOut] = [_run_out(r, runs) for r in rows]
    return RunList(items=items, total=total, limit=limit, offset=offset)


@router.get("/{run_id}", response_model=RunDetail)
def run_detail(run_id: Id, _: Reader, db: StoreDep, runs: ManagerDep) -> RunDetail:
    with db.session() as s:
        return _run_out(get_run(s, run_id), runs, RunDetail)


@router.delete("/{run_id}", status_code=204, responses={409: {"description": "launched"}})
def delete_run(run_id: Id, who: Launcher, db: StoreDep) -> Response:
    """A run that was never launched (its launch refused as busy, or made by mistake) is deleted.
    A run that has started keeps its record: its samples and events are the test's evidence."""
    with db.session() as s:
        _owned(get_run(s, run_id), who, "delete")
        deleted = cast(
            CursorResult[Any],
            s.execute(delete(Run).where(Run.id == run_id, Run.status == "created")),
        )
        if not deleted.rowcount:
            status = get_run(s, run_id).status
            raise HTTPException(
                409, f"Run {run_id} is {status}: only a run never launched can be deleted."
            )
    audit(db, who.username, "delete", f"run {run_id}")
    return Response(status_code=204)


@router.post(
    "/{run_id}/launch",
    response_model=RunOut,
    status_code=202,
    responses={409: {"description": "busy"}},
)
def launch(
    run_id: Id, who: Launcher, db: StoreDep, runs: ManagerDep, body: LaunchIn | None = None
) -> RunOut:
    """Start a created run: its worker opens the bench (or, for a dry run, the twin's model).
    Only its operator or an admin may; only an admin may launch with a sensor overdue for
    calibration, giving the reason (`calibration_override`, audited)."""
    override = body.calibration_override if body else None
    if override is not None and not who.may("admin"):
        raise HTTPException(403, "Only an admin may launch past an overdue calibration.")
    with db.session() as s:
        _owned(get_run(s, run_id), who, "launch")
    try:
        runs.launch(run_id, override)
    except KeyError:
        raise not_found("run", run_id) from None
    except ValueError as exc:  # not a created run (a DELETE or another launch came first)
        raise HTTPException(409, str(exc)) from None
    audit(db, who.username, "launch", f"run {run_id}", calibration_override=override)
    with db.session() as s:
        return _run_out(get_run(s, run_id), runs)


@router.post("/{run_id}/dry-run", response_model=RunOut, status_code=202)
def dry_run(run_id: Id, who: Launcher, db: StoreDep, runs: ManagerDep) -> RunOut:
    """A dry run of this run's configuration against the twin's model, unpaced, as a new run:
    its report predicts the torques and the limit hits before the bench turns."""
    with db.session() as s:
        new_id = dry_run_of(s, get_run(s, run_id), who.username).id
    runs.launch(new_id)
    audit(db, who.username, "dry_run", f"run {new_id}", source=run_id)
    with db.session() as s:
        return _run_out(get_run(s, new_id), runs)


def _owned(run: Run, who: Principal, action: str) -> None:
    """Launching and deleting a run are its operator's (or an admin's); stopping is anyone's."""
    if not who.owns(run.operator):
        raise HTTPException(
            403, f"Run {run.id} is {run.operator}'s: only they or an admin may {action} it."
        )


def _stop(run_id: Id, order: str, who: Principal, db: Store, runs: RunManager) -> StopOrder:
    with db.session() as s:
        status = get_run(s, run_id).status
    stopping = runs.stop(run_id, order, who.username)
    audit(db, who.username, order, f"run {run_id}", running=stopping)
    detail = "safe state ordered" if stopping else f"the run is {status}: nothing to stop"
    return StopOrder(run_id=run_id, status="stopping" if stopping else status, detail=detail)


@router.post("/{run_id}/abort", response_model=StopOrder)
def abort(run_id: Id, who: Launcher, db: StoreDep, runs: ManagerDep) -> StopOrder:
    """A controlled stop: motor torque off, brakes on until the spindles rest."""
    return _stop(run_id, "abort", who, db, runs)


@router.post("/{run_id}/hold", response_model=StopOrder, responses={409: {}})
def hold(run_id: Id, who: Launcher, db: StoreDep, runs: ManagerDep) -> StopOrder:
    """Hold a running run: motor torque off, brakes on until the spindles rest, the plan's time
    paused (worker/hold.py). 409 for a run not running, a dry run, one held already."""
    return _hold_order(run_id, "hold", who, db, runs)


@router.post("/{run_id}/resume", response_model=StopOrder, responses={409: {}})
def resume(run_id: Id, who: Launcher, db: StoreDep, runs: ManagerDep) -> StopOrder:
    """Resume a held run once its spindles rest: the interrupted step again from its start,
    after the bench is checked as for a launch (409 with the reason otherwise)."""
    return _hold_order(run_id, "resume", who, db, runs)


def _hold_order(run_id: Id, order: str, who: Principal, db: Store, runs: RunManager) -> StopOrder:
    with db.session() as s:
        get_run(s, run_id)
    (runs.hold if order == "hold" else runs.resume)(run_id)  # a BusyError is its 409
    audit(db, who.username, order, f"run {run_id}")
    detail = "hold ordered" if order == "hold" else "resume ordered"
    return StopOrder(
        run_id=run_id, status="holding" if order == "hold" else "resuming", detail=detail
    )


@router.post("/{run_id}/estop", response_model=StopOrder)
def estop(run_id: Id, who: Anyone, db: StoreDep, runs: ManagerDep) -> StopOrder:
    """E-stop: the worker's safe state with the e-stop bit, and ESTOP_WORKER straight to the
    bench. Any logged-in user may press it, in any state."""
    return _stop(run_id, "estop", who, db, runs)
