"""A run's samples, events, reports and exports: what managers and the dashboard read once a
run has data (GET /runs/compare, /runs/{id}/data, /events, /report, /report.html,
/paper-figures, /export.csv, /export.mf4). Every read of samples goes chunk by chunk."""

from __future__ import annotations

import math
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from fastapi import APIRouter, HTTPException, Query, Request
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, StreamingResponse
from pydantic import Field
from starlette.background import BackgroundTask

from trackbench.analysis.decimate import minmax_blocks
from trackbench.analysis.export import csv_parts, metadata, write_mdf4
from trackbench.analysis.figures import PAPER_FIGURES_NOTE, paper_figures
from trackbench.analysis.record import RunRecord, SampleDigest
from trackbench.analysis.report import report_html, report_json
from trackbench.api.deps import Id, Reader, StoreDep, get_run
from trackbench.api.errors import unprocessable
from trackbench.api.schemas import ID_MAX, EventOut
from trackbench.api.security import policy, script_hashes
from trackbench.contracts.channels import CHANNELS, COLUMN
from trackbench.service.records import events_of, load_record
from trackbench.store.db import Store
from trackbench.store.samples import count_samples, iter_samples

# included before the runs router: /runs/compare must not be read as a run id
router = APIRouter(prefix="/runs", tags=["run data"])
MAX_POINTS = 100_000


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
            record, digest = load_record(s, get_run(s, run_id), samples=False), SampleDigest()
            blocks = digest.through(iter_samples(s, run_id))
            data = _reduced(blocks, count_samples(s, run_id), names, points)
            out.append({"report": report_json(record, digest), "data": data})
    return {"runs": out}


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
        get_run(s, run_id)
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
        get_run(s, run_id)
        events = events_of(s, run_id)
    return [e for e in events if kind is None or e["kind"] == kind]


def _record(db: Store, run_id: int, samples: bool = True) -> RunRecord:
    """The ended run's record (without its samples if not `samples`); 409 while it goes on."""
    with db.session() as s:
        run = get_run(s, run_id)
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
