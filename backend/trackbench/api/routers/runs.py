"""Runs: create, launch, dry run, abort, e-stop, status with progress; data, events, reports,
exports (CSV, MDF4) and comparison."""

from __future__ import annotations

import math
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from datetime import datetime
from pathlib import Path
from typing import Annotated, Any, TypeVar, cast

import numpy as np
from fastapi import APIRouter, HTTPException, Query, Request, Response
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, StreamingResponse
from pydantic import Field
from sqlalchemy import CursorResult, delete
from sqlalchemy.orm import Session
from starlette.background import BackgroundTask

from trackbench.analysis.decimate import minmax_blocks
from trackbench.analysis.export import csv_parts, metadata, write_mdf4
from trackbench.analysis.record import RunRecord, SampleDigest
from trackbench.analysis.report import (
    PAPER_FIGURES_NOTE,
    paper_figures,
    report_html,
    report_json,
)
from trackbench.api.deps import (
    Anyone,
    Id,
    IdQuery,
    Launcher,
    ManagerDep,
    Reader,
    StoreDep,
    audit,
    not_found,
)
from trackbench.api.errors import unprocessable
from trackbench.api.schemas import ID_MAX, EventOut, RunDetail, RunIn, RunList, RunOut, StopOrder
from trackbench.api.security import policy, script_hashes
from trackbench.contracts.channels import CHANNELS, COLUMN
from trackbench.contracts.verdict import Verdict
from trackbench.service.accounts import Principal
from trackbench.service.admission import (
    BusyError,
)
from trackbench.service.manager import RunManager
from trackbench.service.records import events_of, load_record
from trackbench.service.run_requests import FieldError, RunRequest, dry_run_of, new_run
from trackbench.store.db import Store
from trackbench.store.models import RUN_KINDS, RUN_STATUSES, Run
from trackbench.store.queries import list_runs
from trackbench.store.samples import count_samples, iter_samples

router = APIRouter(prefix="/runs", tags=["runs"])
Out = TypeVar("Out", bound=RunOut)
MAX_POINTS = 100_000


def _run_out(run: Run, runs: RunManager, cls: type[Out] = RunOut, **extra: Any) -> Out:  # type: ignore[assignment]
    active = runs.active(run.id)
    return cls(
        id=run.id,
        kind=run.kind,
        status=run.status,
        bench_id=run.bench_id,
        vehicle_id=run.vehicle_id,
        plan_name=run.plan_name,
        roads=[r for r in run.roads.split(",") if r],
        operator=run.operator,
        created_at=run.created_at,
        started_at=run.started_at,
        ended_at=run.ended_at,
        samples=active.samples if active else run.samples,
        verdict=run.verdict,
        outcome_detail=run.outcome_detail,
        settings=run.settings,
        progress=active.progress() if active else None,
        **extra,
    )


def _get(s: Session, run_id: int) -> Run:
    run = s.get(Run, run_id)
    if run is None:
        raise not_found("run", run_id)
    return run


@router.post("", response_model=RunDetail, status_code=201)
def create_run(body: RunIn, who: Launcher, db: StoreDep, runs: ManagerDep) -> RunDetail:
    """A run configured and stored (status "created"); `launch` starts it."""
    try:
        with db.session() as s:
            run = new_run(s, RunRequest(**body.model_dump()), who.username, runs)
            out = _run_out(run, runs, RunDetail, plan=run.plan, results=[], summary={})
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
    since: datetime | None = None,
    until: datetime | None = None,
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


@router.get("/compare")
def compare(
    _: Reader,
    db: StoreDep,
    ids: Annotated[list[Annotated[int, Field(ge=1, le=ID_MAX)]], Query(min_length=2, max_length=8)],
    channels: Annotated[
        str, Query(max_length=2000)
    ] = "speed_rpm_left,brake_torque_nm_left,brake_torque_nm_right",
    points: Annotated[int, Query(ge=2, le=20_000)] = 1000,
) -> dict[str, Any]:
    """Two or more runs side by side: each one's report content and its channels reduced for an
    overlay on a common time axis (seconds since each run began). Each run is read once, chunk
    by chunk, for its digest and its reduction together: memory bounded whatever the runs'
    lengths (issue 15: eight whole run-hours were ≈ 6 GB)."""
    names = _channel_names(channels)
    out = []
    with db.session() as s:
        for run_id in ids:
            record, digest = load_record(s, _get(s, run_id), samples=False), SampleDigest()
            blocks = digest.through(iter_samples(s, run_id))
            data = _reduced(blocks, count_samples(s, run_id), names, points)
            out.append({"report": report_json(record, digest), "data": data})
    return {"runs": out}


@router.get("/{run_id}", response_model=RunDetail)
def run_detail(run_id: Id, _: Reader, db: StoreDep, runs: ManagerDep) -> RunDetail:
    with db.session() as s:
        run = _get(s, run_id)
        return _run_out(
            run,
            runs,
            RunDetail,
            plan=run.plan,
            results=run.results or [],
            summary=run.summary or {},
        )


@router.delete("/{run_id}", status_code=204, responses={409: {"description": "launched"}})
def delete_run(run_id: Id, who: Launcher, db: StoreDep) -> Response:
    """A run that was never launched (its launch refused as busy, or made by mistake) is deleted.
    A run that has started keeps its record: its samples and events are the test's evidence."""
    with db.session() as s:
        _owned(_get(s, run_id), who, "delete")
        deleted = cast(
            CursorResult[Any],
            s.execute(delete(Run).where(Run.id == run_id, Run.status == "created")),
        )
        if not deleted.rowcount:
            status = _get(s, run_id).status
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
def launch(run_id: Id, who: Launcher, db: StoreDep, runs: ManagerDep) -> RunOut:
    """Start a created run: its worker opens the bench (or, for a dry run, the twin's model).
    Only its operator or an admin may."""
    with db.session() as s:
        _owned(_get(s, run_id), who, "launch")
    try:
        runs.launch(run_id)
    except KeyError:
        raise not_found("run", run_id) from None
    except (BusyError, ValueError) as exc:
        raise HTTPException(409, str(exc)) from None
    audit(db, who.username, "launch", f"run {run_id}")
    with db.session() as s:
        return _run_out(_get(s, run_id), runs)


@router.post("/{run_id}/dry-run", response_model=RunOut, status_code=202)
def dry_run(run_id: Id, who: Launcher, db: StoreDep, runs: ManagerDep) -> RunOut:
    """A dry run of this run's configuration against the twin's model, unpaced, as a new run:
    its report predicts the torques and the limit hits before the bench turns."""
    with db.session() as s:
        new_id = dry_run_of(s, _get(s, run_id), who.username).id
    runs.launch(new_id)
    audit(db, who.username, "dry_run", f"run {new_id}", source=run_id)
    with db.session() as s:
        return _run_out(_get(s, new_id), runs)


def _owned(run: Run, who: Principal, action: str) -> None:
    """Launching and deleting a run are its operator's (or an admin's); stopping is anyone's."""
    if not who.owns(run.operator):
        raise HTTPException(
            403, f"Run {run.id} is {run.operator}'s: only they or an admin may {action} it."
        )


def _stop(run_id: Id, order: str, who: Principal, db: Store, runs: RunManager) -> StopOrder:
    with db.session() as s:
        status = _get(s, run_id).status
    stopping = runs.stop(run_id, order, who.username)
    audit(db, who.username, order, f"run {run_id}", running=stopping)
    detail = "safe state ordered" if stopping else f"the run is {status}: nothing to stop"
    return StopOrder(run_id=run_id, status="stopping" if stopping else status, detail=detail)


@router.post("/{run_id}/abort", response_model=StopOrder)
def abort(run_id: Id, who: Launcher, db: StoreDep, runs: ManagerDep) -> StopOrder:
    """A controlled stop: motor torque off, brakes on until the spindles rest."""
    return _stop(run_id, "abort", who, db, runs)


@router.post("/{run_id}/estop", response_model=StopOrder)
def estop(run_id: Id, who: Anyone, db: StoreDep, runs: ManagerDep) -> StopOrder:
    """E-stop: the worker's safe state with the e-stop bit, and ESTOP_WORKER straight to the
    bench. Any logged-in user may press it, in any state."""
    return _stop(run_id, "estop", who, db, runs)


# -- data -----------------------------------------------------------------------------------
def _channel_names(text: str | None) -> list[str]:
    if not text:
        return list(CHANNELS[1:])
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in COLUMN or n == "t_s"]
    if unknown:
        raise unprocessable(
            "channels",
            f"unknown channel {unknown[0]!r}; expected some of {', '.join(CHANNELS[1:])}",
            "query",
        )
    return names


def _json_values(values: np.ndarray) -> list[float | None]:
    return [float(v) if math.isfinite(v) else None for v in values.tolist()]


def _reduced(
    blocks: Iterable[np.ndarray], samples: int, names: list[str], points: int | None
) -> dict[str, Any]:
    """`samples` samples, given block by block, at full resolution or reduced to `points`."""
    columns = [COLUMN[n] for n in names]
    # min and max come in pairs: an odd count is rounded down
    rows = minmax_blocks(blocks, samples, columns, None if points is None else points - points % 2)
    return {
        "samples": samples,
        "decimated": len(rows) < samples,
        "t_s": _json_values(rows[:, 0]),
        "channels": {n: _json_values(rows[:, k + 1]) for k, n in enumerate(names)},
    }


@router.get("/{run_id}/data")
def run_data(
    run_id: Id,
    _: Reader,
    db: StoreDep,
    request: Request,
    channels: Annotated[
        str | None, Query(max_length=2000, description="comma-separated; default all")
    ] = None,
    points: Annotated[
        int | None, Query(ge=2, le=MAX_POINTS, description="reduce to this many (min/max kept)")
    ] = None,
    t0_s: Annotated[float | None, Query(ge=0, le=1e7)] = None,
    t1_s: Annotated[float | None, Query(ge=0, le=1e7)] = None,
) -> JSONResponse:
    """Stored samples at full resolution, or reduced for plotting: per bucket the min and the
    max of each channel in the order they happened, so no peak is lost. Full resolution only up
    to the setting max_full_values (samples × channels): beyond, `points`, a shorter window or
    the exports (issue 15: a run-hour at full resolution was ≈ 8 GB in the service's memory)."""
    names = _channel_names(channels)
    with db.session() as s:
        _get(s, run_id)
        cap = request.app.state.settings.max_full_values
        samples = count_samples(s, run_id, t0_s, t1_s)
        if points is None:
            values = samples * (1 + len(names))
            if values > cap:
                raise unprocessable(
                    "points",
                    f"required: this window holds {values} values at full resolution, over "
                    f"{cap}; ask for points (≤ {MAX_POINTS}), a shorter t0_s–t1_s, fewer "
                    "channels, or export.csv / export.mf4",
                    "query",
                )
        reduced = _reduced(iter_samples(s, run_id, t0_s, t1_s), samples, names, points)
    # straight to JSON: FastAPI's encoder would walk every one of the values again
    return JSONResponse({"run_id": run_id, **reduced})


@router.get("/{run_id}/events", response_model=list[EventOut])
def run_events(
    run_id: Id, _: Reader, db: StoreDep, kind: str | None = None
) -> list[dict[str, object]]:
    with db.session() as s:
        _get(s, run_id)
        events = events_of(s, run_id)
    return [e for e in events if kind is None or e["kind"] == kind]


# -- reports and exports ------------------------------------------------------------------
def _record(db: Store, run_id: int, samples: bool = True) -> RunRecord:
    """The ended run's record (without its samples if not `samples`); 409 while it goes on."""
    with db.session() as s:
        run = _get(s, run_id)
        if run.status in ("created", "running"):
            raise HTTPException(
                409, f"Run {run_id} is {run.status}; its report comes when it ends."
            )
        return load_record(s, run, samples)


@router.get("/{run_id}/report")
def report(run_id: Id, _: Reader, db: StoreDep) -> dict[str, Any]:
    """The Table 3 style table, configuration, events and figures, as JSON (with the sample
    count and the raw data's SHA-256, so the samples are read)."""
    return report_json(_record(db, run_id))


@router.get("/{run_id}/paper-figures")
def paper_figures_of(run_id: Id, _: Reader, db: StoreDep) -> dict[str, Any]:
    """The paper's Figs. 26–28 from the run's samples, as plotly figures, with what they show
    on this bench (the report draws the same)."""
    return {"note": PAPER_FIGURES_NOTE, "figures": paper_figures(_record(db, run_id))}


@router.get("/{run_id}/report.html", response_class=HTMLResponse)
def report_page(run_id: Id, _: Reader, db: StoreDep, download: bool = False) -> HTMLResponse:
    """The printable report; `download=true` gives a self-contained file (plotly.js inside)."""
    record = _record(db, run_id)
    html = report_html(record, "inline" if download else "/static/plotly.min.js")
    # its inline scripts (the figures; plotly.js too when downloaded) by hash, nothing else
    headers = {"Content-Security-Policy": policy(script_hashes(html))}
    if download:
        headers["Content-Disposition"] = f'attachment; filename="run-{run_id}-report.html"'
    return HTMLResponse(html, headers=headers)


@router.get("/{run_id}/export.csv")
def export_csv(run_id: Id, _: Reader, db: StoreDep) -> StreamingResponse:
    """Every sample as CSV (analysis/export.py), streamed: the chunks are read twice, one at a
    time, once for the SHA-256 the header carries and once for the rows, so a run of any length
    exports in bounded memory (issue 15: the whole run as Python lists was ≈ 8 GB a run-hour)."""
    record, digest = _record(db, run_id, samples=False), SampleDigest()
    with db.session() as s:
        for block in iter_samples(s, run_id):
            digest.update(block)
    identity = metadata(record, digest)

    def body() -> Iterator[bytes]:
        with db.session() as s:
            yield from csv_parts(identity, iter_samples(s, run_id))

    return StreamingResponse(
        body(),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="run-{run_id}.csv"'},
    )


@router.get("/{run_id}/export.mf4")
def export_mf4(run_id: Id, _: Reader, db: StoreDep) -> FileResponse:
    """ASAM MDF 4 (asammdf): every channel with its unit; run, plan, vehicle, SHA-256 inside.
    Written chunk by chunk into a temporary file that is sent, then deleted: bounded memory."""
    record = _record(db, run_id, samples=False)
    folder = tempfile.mkdtemp(prefix="trackbench-mf4-")
    path = Path(folder) / f"run-{run_id}.mf4"
    try:
        with db.session() as s:
            write_mdf4(record, iter_samples(s, run_id), path)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return FileResponse(
        path,
        media_type="application/octet-stream",
        filename=path.name,
        background=BackgroundTask(shutil.rmtree, folder, ignore_errors=True),
    )
