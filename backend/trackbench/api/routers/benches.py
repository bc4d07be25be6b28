"""Benches: status (connection, heartbeat, current run, alarms, a latched e-stop), limits, the
bench e-stop and its reset."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException, Request
from sqlalchemy import select

from trackbench.api.deps import (
    Admin,
    Anyone,
    Id,
    Launcher,
    ManagerDep,
    Reader,
    StoreDep,
    audit,
    not_found,
)
from trackbench.api.errors import unprocessable
from trackbench.api.schemas import EStopResetIn, LimitsIn, StopOrder
from trackbench.loadsim.plant import Bench
from trackbench.physics.validation import ParameterError
from trackbench.service.calibration import states
from trackbench.service.manager import RunManager
from trackbench.store.models import BenchRow
from trackbench.worker.safety import default_limits, with_overrides

router = APIRouter(prefix="/benches", tags=["benches"])


def _limits(bench: BenchRow) -> list[dict[str, Any]]:
    limits = with_overrides(default_limits(Bench()), bench.limits or {})
    return [
        {
            "name": lim.name,
            "channel": lim.channel,
            "warning": lim.warning,
            "critical": lim.critical,
            "delay_s": lim.delay_s,
            "unit": lim.unit,
            "rating": lim.rating,
        }
        for lim in limits
    ]


def _calibration(request: Request, bench_id: int) -> dict[str, Any]:
    """Per sensor: its state and newest record (routers/calibration.py)."""
    with request.app.state.store.session() as s:
        return states(s, bench_id)


def _bench_json(request: Request, bench: BenchRow, runs: RunManager) -> dict[str, Any]:
    monitor = request.app.state.monitors.get(bench.id)
    status = monitor.status.as_json() if monitor else {"connected": False, "state": "unknown"}
    status["current_run_id"] = run_id = runs.bench_run(bench.id)
    active = runs.active(run_id) if run_id else None
    alarms = [e for e in active.events if e.kind == "alarm"][-20:] if active else []
    status["alarms"] = [{"t_s": e.t_s, "cause": e.cause, "detail": e.detail} for e in alarms]
    latch = monitor.latch if monitor else None
    status["estop"] = latch.as_json() if latch else {"latched": False}
    return {
        "id": bench.id,
        "name": bench.name,
        "axle": bench.axle,
        "bus": bench.bus,
        "twin": bench.twin,
        "link_timeout_s": bench.link_timeout_s,
        # issue 11: a hardware bench keeps its own clock; the twin can step with the worker
        "clocks": ["lockstep", "realtime"] if bench.twin else ["realtime"],
        "status": status,
        "limits": _limits(bench),
        "calibration": _calibration(request, bench.id),
    }


@router.get("")
def benches(request: Request, _: Reader, db: StoreDep, runs: ManagerDep) -> list[dict[str, Any]]:
    with db.session() as s:
        rows = list(s.scalars(select(BenchRow).order_by(BenchRow.id)))
    return [_bench_json(request, b, runs) for b in rows]


@router.get("/{bench_id}")
def bench(
    bench_id: Id, request: Request, _: Reader, db: StoreDep, runs: ManagerDep
) -> dict[str, Any]:
    with db.session() as s:
        row = s.get(BenchRow, bench_id)
    if row is None:
        raise not_found("bench", bench_id)
    return _bench_json(request, row, runs)


@router.put("/{bench_id}/limits")
def set_limits(bench_id: Id, body: LimitsIn, who: Admin, db: StoreDep) -> list[dict[str, Any]]:
    """Change the bench's safety settings: warning / critical levels and delays (by limit name;
    a critical level at most the bench's rating) and its link timeout; the next run uses
    them. Admins only: a technician cannot loosen them."""
    changes = {name: c.model_dump(exclude_none=True) for name, c in body.limits.items()}
    with db.session() as s:
        row = s.get(BenchRow, bench_id)
        if row is None:
            raise not_found("bench", bench_id)
        merged = {name: {**(row.limits or {}).get(name, {}), **c} for name, c in changes.items()}
        merged = {**(row.limits or {}), **merged}
        try:
            with_overrides(default_limits(Bench()), merged)
        except ParameterError as exc:
            raise unprocessable(
                f"limits.{exc.field}", f"expected {exc.expected}, got {exc.got!r}"
            ) from None
        before = {"limits": row.limits, "link_timeout_s": row.link_timeout_s}
        row.limits = merged
        if body.link_timeout_s is not None:
            row.link_timeout_s = body.link_timeout_s
        after = {"limits": merged, "link_timeout_s": row.link_timeout_s}
        out = _limits(row)
    audit(db, who.username, "limits_changed", f"bench {bench_id}", before=before, after=after)
    return out


@router.post("/{bench_id}/estop", response_model=StopOrder)
def estop(bench_id: Id, request: Request, who: Anyone, db: StoreDep, runs: ManagerDep) -> StopOrder:
    """E-stop the bench: the bench is told directly (ESTOP_WORKER), then whatever runs on it
    goes to its safe state. Any logged-in user may press it; it is never refused for state.
    Nothing comes before the press but the caller's authentication: a bench with a bus is found
    among the service's monitors, the store is asked only about one without."""
    if bench_id not in request.app.state.monitors:
        with db.session() as s:
            if s.get(BenchRow, bench_id) is None:
                raise not_found("bench", bench_id)
    run_id, problem = runs.estop_bench(bench_id, who.username)
    audit(db, who.username, "estop", f"bench {bench_id}", run_id=run_id, problem=problem)
    detail = problem or "e-stop sent to the bench" + (f"; run {run_id} stopping" if run_id else "")
    return StopOrder(
        run_id=run_id, status="estop" if not problem else "estop_unconfirmed", detail=detail
    )


@router.post("/{bench_id}/estop/reset")
def estop_reset(
    bench_id: Id,
    body: EStopResetIn,
    request: Request,
    who: Launcher,
    db: StoreDep,
    runs: ManagerDep,
) -> dict[str, Any]:
    """Clear the bench's latched e-stop: the only way out of it. Refused (409) while a run is
    still on the bench or the bench keeps its latch (its own button still pressed); the reset
    and its reason are audited either way."""
    with db.session() as s:
        row = s.get(BenchRow, bench_id)
    if row is None:
        raise not_found("bench", bench_id)
    monitor = request.app.state.monitors.get(bench_id)
    latch = monitor.latch if monitor else None
    holder = runs.bench_run(bench_id)
    if holder is not None:
        problem = f"run {holder} is still on the bench; reset its e-stop once the run has ended"
    elif monitor is None:
        problem = "the bench has no bus configured"
    else:
        problem = monitor.reset()
    audit(
        db,
        who.username,
        "estop_reset",
        f"bench {bench_id}",
        reason=body.reason,
        latched_by=latch.by if latch else None,
        refused=problem or None,
    )
    if problem:
        raise HTTPException(409, f"not reset: {problem}")
    return _bench_json(request, row, runs)
