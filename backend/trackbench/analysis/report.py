"""The report of a run: one printable HTML page, and the same content as JSON for the web app.

The HTML is self-contained by default (plotly.js inlined) because the bench PCs have no internet
and a report must still open from a USB stick years later. Every text from the run is escaped.
"""

from __future__ import annotations

import functools
import html
import json
import math
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np
from plotly.offline import get_plotlyjs

from trackbench.analysis import paper_views as views
from trackbench.analysis.decimate import minmax
from trackbench.analysis.export import unit_of
from trackbench.analysis.record import RunRecord, SampleDigest, bench_sha256, raw_sha256
from trackbench.analysis.stops import ACCEPTANCE_LIMIT, CHANNELS, TABLE3, VERDICT_CHANNELS
from trackbench.contracts.channels import COLUMN
from trackbench.contracts.verdict import run_verdict
from trackbench.physics.brakes import with_blending

PLOT_POINTS = 2000  # per figure: enough for a page width, little enough for a browser
LABELS = {
    "left_torque": "Left brake torque",
    "right_torque": "Right brake torque",
    "speed": "Speed",
    "chamber_torque": "Chamber torque",
}
#: id, title, recorded channels (a reference or target drawn dashed).
PLOTS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("plot-torque", "Brake torques", ("brake_torque_nm_left", "brake_torque_nm_right")),
    (
        "plot-chamber",
        "Chamber torque and the model's transfer torque T_d",
        ("chamber_torque_nm", "transfer_torque_nm"),
    ),
    (
        "plot-speed",
        "Spindle speeds and their targets",
        ("speed_rpm_left", "speed_rpm_right", "target_rpm_left", "target_rpm_right"),
    ),
    ("plot-radius", "Turning radius R (∞ while straight: not drawn)", ("radius_m",)),
)
DASHED = ("target_rpm_left", "target_rpm_right", "transfer_torque_nm")

CSS = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5rem; color: #111; }
nav a { margin-right: 1rem; }
table { border-collapse: collapse; margin: 0.5rem 0 1rem; }
th, td { border: 1px solid #bbb; padding: 0.2rem 0.5rem; text-align: left; vertical-align: top; }
th { background: #eee; }
.pass { color: #075; font-weight: 600; }
.fail { color: #b00; font-weight: 600; }
.reported, .paper, .difference, .note { color: #555; font-size: 0.85em; }
.paper, .difference, .note { display: block; }
.verdict { padding: 0.1rem 0.5rem; border: 2px solid currentColor; }
.plot { height: 340px; }
@media print {
  nav { display: none !important; }
  body { margin: 0; }
  table, tr, figure, .plot { break-inside: avoid; page-break-inside: avoid; }
  thead { display: table-header-group; }
  h2 { break-after: avoid; page-break-after: avoid; }
}
"""


def verdict(record: RunRecord) -> str:
    """The run's verdict by the one rule (contracts/verdict.py)."""
    return run_verdict(record.status, [result.get("verdict") for result in record.results])


def report_json(record: RunRecord, digest: SampleDigest | None = None) -> dict[str, Any]:
    """The report's content without the samples; JSON-safe (non-finite numbers become null).
    The `digest` of a record read without its data (the compare, chunk by chunk) is given."""
    digest = digest or SampleDigest().update(record.data)
    content = {
        "run": {
            "run_id": record.run_id,
            "plan_name": record.plan_name,
            "status": record.status,
            "operator": record.operator,
            "created_at": record.created_at,
            "started_at": record.started_at,
            "ended_at": record.ended_at,
            "samples": digest.samples,
            "raw_sha256": digest.raw,
            "bench_sha256": digest.bench,
        },
        "verdict": verdict(record),
        "configuration": {
            "plan": record.plan,
            "vehicle": record.vehicle,
            "bench": record.bench,
            "settings": record.settings,
        },
        "results": [_with_table3(result) for result in record.results],
        "events": record.events,
        "summary": record.summary,
    }
    jsonable: dict[str, Any] = _jsonable(content)
    return jsonable


def report_html(record: RunRecord, plotlyjs: str = "inline") -> str:
    """The whole HTML document; `plotlyjs` "inline" embeds plotly.js, else it is the script URL."""
    overall = verdict(record)
    title = f"Run {record.run_id}: {record.plan_name} — {record.status}, {overall}"
    plots, figures = _plots(record)
    views, view_figures = _paper_views(record)
    body = "\n".join(
        (
            _nav(),
            _header(record, overall),
            _table3(record),
            _basis(record),
            _fidelity(record),
            _configuration(record),
            _events(record),
            _summary(record),
            plots,
            views,
        )
    )
    figures.update(view_figures)
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{_esc(title)}</title>\n<style>{CSS}</style>\n"
        f"{_plotly_script(plotlyjs)}\n</head>\n<body>\n{body}\n"
        f"{_figures_script(figures)}\n</body>\n</html>\n"
    )


def _with_table3(result: Mapping[str, Any]) -> dict[str, Any]:
    """The stop's entry with the paper's Table 3 figures for its road beside (None if none)."""
    return {**result, "table3": result.get("table3") or TABLE3.get(str(result.get("road")))}


def _limit(result: Mapping[str, Any]) -> float:
    return float(result.get("limit") or ACCEPTANCE_LIMIT)


def _jsonable(value: Any) -> Any:
    """Plain JSON types: numpy scalars and arrays unwrapped, NaN and ±∞ as None."""
    if isinstance(value, np.ndarray | np.generic):
        return _jsonable(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if value is None or isinstance(value, str | int | bool):
        return value
    return str(value)


def _text(value: Any) -> str:
    """A value as an engineer reads it: None a dash, numbers short, structures as JSON."""
    if value is None:
        return "—"
    if isinstance(value, float):
        if math.isnan(value):
            return "—"
        return f"{value:.6g}".replace("inf", "∞")
    if isinstance(value, Mapping | list | tuple):
        return json.dumps(_jsonable(value), ensure_ascii=False)
    return str(value)


def _esc(value: Any) -> str:
    return html.escape(_text(value))


def _table(headers: list[str], rows: list[list[str]], caption: str = "") -> str:
    """A table of already escaped cells (headers are escaped here)."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    thead = f"<thead><tr>{head}</tr></thead>" if any(headers) else ""
    body = "\n".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    cap = f"<caption>{caption}</caption>" if caption else ""
    return f"<table>{cap}{thead}\n<tbody>\n{body}\n</tbody></table>"


def _flat(mapping: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(dotted key, value) of a mapping with mappings in it ("blending.retarder_only_above_rpm")."""
    for key, value in mapping.items():
        if isinstance(value, Mapping):
            yield from _flat(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def _pairs(mapping: Mapping[str, Any]) -> str:
    """A two-column table of a mapping, or a note when it is empty."""
    if not mapping:
        return "<p>None.</p>"
    return _table(["", ""], [[_esc(k), _esc(v)] for k, v in _flat(mapping)])


def _nav() -> str:
    links = (
        ("results", "Table 3"),
        ("basis", "What E rests on"),
        ("fidelity", "Load-simulation fidelity"),
        ("configuration", "Configuration"),
        ("events", "Alarms and events"),
        ("loop", "Loop and bus"),
        ("plots", "Plots"),
        ("paper-figures", "The paper's Figs. 26–28"),
    )
    return "<nav>" + "".join(f'<a href="#{a}">{t}</a>' for a, t in links) + "</nav>"


def _header(record: RunRecord, overall: str) -> str:
    mark = "pass" if overall == "pass" else "fail" if overall == "fail" else "reported"
    run = {
        "Status": record.status,
        "Operator": record.operator,
        "Created": record.created_at,
        "Started": record.started_at,
        "Ended": record.ended_at,
        "Samples": record.data.shape[0],
        "Raw data SHA-256": raw_sha256(record.data),
        "Bench data SHA-256 (the same for the same inputs on the lockstep clock)": bench_sha256(
            record.data
        ),
    }
    return (
        f"<h1>Run {_esc(record.run_id)}: {_esc(record.plan_name)} — {_esc(record.status)}"
        f' <span class="verdict {mark}">{_esc(overall)}</span></h1>\n{_pairs(run)}'
    )


def _e_cell(result: Mapping[str, Any], channel: str) -> str:
    """E_max of one channel: value, pass/fail against the stop's limit, the paper's figure."""
    e = (result.get("e_max") or {}).get(channel)
    limit = _limit(result)
    within = e is not None and e < limit
    if channel in VERDICT_CHANNELS:
        mark = f'<span class="{"pass" if within else "fail"}">{"pass" if within else "fail"}</span>'
    elif e is not None:
        mark = f'<span class="reported">{"within" if within else "over"} limit</span>'
    else:
        mark = ""
    value = "—" if e is None else f"{e * 100:.2f} %"
    paper = (_with_table3(result)["table3"] or {}).get(channel)
    cell = f"{value} {mark}"
    if paper is not None:
        cell += f' <span class="paper">paper {paper * 100:.1f} %</span>'
    if channel == "chamber_torque":
        cell += _difference(result, channel)
    note = (result.get("notes") or {}).get(channel)
    if note:
        cell += f' <span class="note">{_esc(note)}</span>'
    return cell


def _difference(result: Mapping[str, Any], channel: str) -> str:
    """The chamber torque against T_d in N·m (error.py step 6): a relative E over a reference
    that passes through zero says little."""
    rms = (result.get("difference_rms") or {}).get(channel)
    peak = (result.get("difference_peak") or {}).get(channel)
    if rms is None or peak is None:
        return ""
    return f' <span class="difference">RMS {rms:.1f} N·m, peak {peak:.0f} N·m</span>'


def _table3(record: RunRecord) -> str:
    headers = ["Stop", "Road", "p / MPa", "Limit", *(LABELS[c] for c in CHANNELS), "Verdict"]
    headers[-2] += " (reported, not in the verdict)"
    rows = []
    for number, result in enumerate(record.results, start=1):
        stop_verdict = str(result.get("verdict"))
        rows.append(
            [
                str(number),
                _esc(result.get("road")),
                _esc(result.get("pressure_mpa")),
                f"{_limit(result) * 100:.1f} %",
                *(_e_cell(result, c) for c in CHANNELS),
                f'<span class="{"pass" if stop_verdict == "pass" else "fail"}">'
                f"{_esc(stop_verdict)}</span>",
            ]
        )
    caption = (
        "E_max per channel and stop (physics.md §5) against the stop's limit; beside it the "
        "paper's Table 3 figure for that road"
    )
    table = _table(headers, rows, caption) if rows else "<p>No stop was compared.</p>"
    notes = "".join(
        f"<li>Stop {number}: {_esc(result['attribution'])}</li>"
        for number, result in enumerate(record.results, start=1)
        if result.get("attribution")
    )
    attribution = f'<ul class="attribution">{notes}</ul>' if notes else ""
    return (
        '<h2 id="results">Vehicle equivalence (the verdict): Table 3, error per stop</h2>\n'
        f"{table}{attribution}"
    )


def _ms(value: Any) -> str:
    return "—" if value is None else f"{1e3 * float(value):.1f} ms"


def _pct(value: Any) -> str:
    return "—" if value is None else f"{100 * float(value):.2f} %"


def _per_channel(mapping: Mapping[str, Any] | None, show: Any = _text) -> str:
    """L / R / speed of one per-channel figure."""
    values = mapping or {}
    return " / ".join(html.escape(show(values.get(c))) for c in VERDICT_CHANNELS)


def _basis(record: RunRecord) -> str:
    """Per stop: the lag applied, E without it, the lag a fit finds (reported, not applied),
    what the masks and the spike filter took (physics.md §5)."""
    rows = []
    for number, r in enumerate(record.results, start=1):
        fitted = r.get("fitted_lag_s") or {}
        bound = r.get("fit_at_bound") or {}
        fit = " / ".join(
            _ms(fitted.get(k)) + (" (at its bound)" if bound.get(k) else "")
            for k in ("left_torque", "right_torque")
        )
        rows.append(
            [
                str(number),
                _esc(r.get("reference", "nominal models")),
                _ms((r.get("lag_s") or {}).get("left_torque")),
                _per_channel(r.get("e_max_unaligned"), _pct),
                html.escape(fit),
                _per_channel(r.get("masked")),
                _per_channel(r.get("removed")),
            ]
        )
    headers = [
        "Stop",
        "Reference",
        "Lag applied (the link's, measured)",
        "E_max without it: left / right / speed",
        "Torque lag fitted, not applied: left / right",
        "Masked samples",
        "Spikes removed",
    ]
    table = _table(headers, rows) if rows else "<p>No stop was compared.</p>"
    return f'<h2 id="basis">What E rests on</h2>\n{table}'


def _fidelity(record: RunRecord) -> str:
    """Per stop: the load simulation against its own vehicle, and the brakes against their
    model (the reference's)."""
    rows = []
    for number, r in enumerate(record.results, start=1):
        f = r.get("fidelity") or {}
        brakes = r.get("brake_model") or {}
        at_limit = f.get("motor_at_limit_s")
        rows.append(
            [
                str(number),
                html.escape(_pct(f.get("speed_e_max"))),
                html.escape(_pct(f.get("inertia_error"))),
                html.escape(_pct(f.get("rig_inertia_error"))),
                "—" if at_limit is None else f"{float(at_limit):.3f} s",
                html.escape(_shaft(f)),
                " / ".join(html.escape(_pct(brakes.get(side))) for side in ("left", "right")),
            ]
        )
    headers = [
        "Stop",
        "Speed E_max against the emulated vehicle",
        "Inertia the brakes felt − the vehicle's",
        "Rig inertia fitted − nominal",
        "Loading motor at its limit",
        "Chamber torque against the vehicle's T_d: E_max, RMS",
        "Brakes − their model: left / right",
    ]
    table = _table(headers, rows) if rows else "<p>No stop was compared.</p>"
    return f'<h2 id="fidelity">Load-simulation fidelity</h2>\n{table}\n{_shaft_used(record)}'


def _shaft_used(record: RunRecord) -> str:
    """The shaft model the hard axle's controller ran on: identified at the first spin-up
    (loadsim.shaft_identification), or the configured one when no spin-up identified it."""
    found = [
        e for e in record.events if e.get("kind") == "identified" and e.get("cause") == "shaft"
    ]
    if found:
        when, what = _esc(found[0].get("t_s")), _esc(found[0].get("detail"))
        return f"<p>The shaft, identified at {when} s: {what}.</p>"
    if record.bench.get("axle") == "independent":
        return "<p>Independent sides: no shaft between them.</p>"
    return "<p>The shaft as configured: no spin-up identified it in this run.</p>"


def _shaft(fidelity: Mapping[str, Any]) -> str:
    """The hard axle's controller: the chamber torque against the emulated vehicle's T_d."""
    rms = fidelity.get("chamber_rms_nm")
    if rms is None:
        return "—"
    return f"{_pct(fidelity.get('chamber_e_max'))}, {float(rms):.1f} N·m"


def _configuration(record: RunRecord) -> str:
    steps = record.plan.get("steps") or []
    if steps and all(isinstance(s, Mapping) for s in steps):
        keys = list(dict.fromkeys(k for s in steps for k in s))
        plan = _table(
            ["#", *keys],
            [[str(i), *(_esc(s.get(k)) for k in keys)] for i, s in enumerate(steps, start=1)],
        )
    else:
        plan = f"<p>{_esc(steps)}</p>"
    vehicle = {k: v for k, v in record.vehicle.items() if k != "parameters"}
    return (
        f'<h2 id="configuration">Configuration</h2>\n<h3>Plan {_esc(record.plan_name)}</h3>\n'
        f"{plan}\n<h3>Vehicle</h3>\n{_pairs(vehicle)}\n<h4>Parameters</h4>\n"
        f"{_pairs(record.vehicle.get('parameters') or {})}\n<h3>Bench</h3>\n{_pairs(record.bench)}"
        f"\n<h3>Settings</h3>\n{_pairs({k: v for k, v in record.settings.items() if k != 'twin'})}"
        f"\n<h3>The twin's truth</h3>\n{_truth(record.settings)}"
    )


def _truth(settings: Mapping[str, Any]) -> str:
    """How the twin's hardware differed from the nominal models in this run (bench/truth.py)."""
    if "twin" not in settings:
        return "<p>Not recorded: the run is older than the twin's truth (a nominal twin).</p>"
    if settings["twin"] is None:
        return (
            "<p>None set by the run: the bench's own hardware (or the twin on its own clock).</p>"
        )
    return _pairs(settings["twin"])


def _events(record: RunRecord) -> str:
    keys = ("t_s", "kind", "cause", "detail", "value")
    rows = [[_esc(event.get(k)) for k in keys] for event in record.events]
    table = _table(list(keys), rows) if rows else "<p>No alarms or events.</p>"
    return f'<h2 id="events">Alarms and events</h2>\n{table}'


def _summary(record: RunRecord) -> str:
    flat: dict[str, Any] = {}
    for key, value in record.summary.items():
        if isinstance(value, Mapping):
            flat.update({f"{key}.{k}": v for k, v in value.items()})
        else:
            flat[key] = value
    return f'<h2 id="loop">Loop and bus</h2>\n{_pairs(flat)}'


def _plots(record: RunRecord) -> tuple[str, dict[str, Any]]:
    """The plots section and, per plot id, its plotly figure (data decimated by minmax)."""
    if record.data.shape[0] == 0:
        return '<h2 id="plots">Plots</h2>\n<p>No samples were recorded.</p>', {}
    figures: dict[str, Any] = {}
    divs = []
    for plot_id, title, channels in PLOTS:
        figures[plot_id] = _figure(record.data, title, channels)
        divs.append(f'<figure><div id="{plot_id}" class="plot"></div></figure>')
    return '<h2 id="plots">Plots</h2>\n' + "\n".join(divs), figures


def _figure(data: np.ndarray, title: str, channels: tuple[str, ...]) -> dict[str, Any]:
    """A plotly figure of recorded `channels` against t_s; non-finite values leave gaps."""
    series = {name: data[:, COLUMN[name]] for name in channels}
    return _series_figure(data[:, 0], series, title, unit_of(channels[0]))


#: what the paper's Figs. 26–28 show on this bench (the report and the dashboard say it)
PAPER_FIGURES_NOTE = (
    "The paper finds the sum of the end torques twice the chamber torque (Fig. 26): its meter "
    "carries one brake's whole torque. On this bench each spindle has its own loading motor, and "
    "the axle between them carries only what one side passes to the other, about T_d; the sum "
    "goes to the motors and flywheels (docs/bench.md)."
)


def _paper_views(record: RunRecord) -> tuple[str, dict[str, Any]]:
    """The section of the paper's Figs. 26–28, and their figures."""
    heading = '<h2 id="paper-figures">The paper\'s Figs. 26–28</h2>\n'
    figures = paper_figures(record)
    if not figures:
        return heading + "<p>No samples were recorded.</p>", {}
    divs = "\n".join(f'<figure><div id="{k}" class="plot"></div></figure>' for k in figures)
    return f"{heading}<p>{_esc(PAPER_FIGURES_NOTE)}</p>\n{divs}", figures


def paper_figures(record: RunRecord) -> dict[str, Any]:
    """The paper's Figs. 26–28 (analysis/paper_views.py) as plotly figures by id; none
    without samples."""
    data = record.data
    if data.shape[0] == 0:
        return {}
    t = views.column(data, "t_s")
    total, chamber = views.end_torques(data)
    speed = 0.5 * (views.column(data, "speed_rpm_left") + views.column(data, "speed_rpm_right"))
    # the stages by the emulated wheel's speed, which the brakes blend by (worker/loop.py)
    target = 0.5 * (views.column(data, "target_rpm_left") + views.column(data, "target_rpm_right"))
    stage = views.blending_stage(target, with_blending(record.settings.get("blending", {})))
    braking = np.isin(views.column(data, "step"), _brake_steps(record.plan))
    stage[~braking] = 0  # stages mark the stops only, not the spin-ups through the thresholds
    lines = [_vertical(at) for at, entered in views.stage_changes(t, stage) if entered]
    return {
        "fig-26": _series_figure(
            t,
            {"T_L + T_R": total, "2 × chamber torque": chamber},
            "Fig. 26: the end torques' sum and twice the chamber torque",
            "N·m",
        ),
        "fig-27": _series_figure(
            t,
            {
                "T_L − T_R": views.end_torque_difference(data),
                "retarder left": views.column(data, "retarder_torque_nm_left"),
                "retarder right": views.column(data, "retarder_torque_nm_right"),
                "speed (rpm, right axis)": speed,
            },
            "Fig. 27: the end torques' difference, the retarders and the speed's three stages "
            "(dotted: a stage begins)",
            "N·m",
            shapes=lines,
        ),
        "fig-28": _series_figure(
            t,
            {
                "T_d/i_r": views.column(data, "transfer_torque_nm"),
                "R (m, right axis)": views.column(data, "radius_m"),
            },
            "Fig. 28: the transfer torque and the turning radius R (∞ while straight: not drawn)",
            "N·m",
        ),
    }


def _vertical(t_s: float) -> dict[str, Any]:
    """A dotted vertical line across the plot at t_s (a plotly shape)."""
    line = {"dash": "dot", "width": 1}
    return {
        "type": "line",
        "xref": "x",
        "yref": "paper",
        "x0": t_s,
        "x1": t_s,
        "y0": 0,
        "y1": 1,
        "line": line,
    }


def _brake_steps(plan: Mapping[str, Any]) -> list[int]:
    """The indices of the plan's brake steps (the recorded `step` column's values)."""
    steps = plan.get("steps") or []
    return [
        k
        for k, step in enumerate(steps)
        if isinstance(step, Mapping) and step.get("kind") == "brake"
    ]


def _series_figure(
    t: np.ndarray,
    series: Mapping[str, np.ndarray],
    title: str,
    unit: str,
    shapes: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """A plotly figure of `series` against t, decimated by minmax: a reference or target
    (DASHED) drawn dashed, a series whose name says "right axis" on the second y axis."""
    points = minmax(
        np.column_stack([t, *series.values()]), list(range(1, len(series) + 1)), PLOT_POINTS
    )
    x = _jsonable(points[:, 0])
    traces = [
        {
            "type": "scatter",
            "mode": "lines",
            "name": name,
            "x": x,
            "y": _jsonable(points[:, k]),
            "yaxis": "y2" if "right axis" in name else "y",
            "line": {"dash": "dash" if name in DASHED else "solid", "width": 1},
        }
        for k, name in enumerate(series, start=1)
    ]
    layout = {
        "title": {"text": title},
        "xaxis": {"title": {"text": "t / s"}},
        "yaxis": {"title": {"text": unit}},
        "yaxis2": {"overlaying": "y", "side": "right", "showgrid": False},
        "shapes": shapes or [],
        "margin": {"l": 60, "r": 60, "t": 40, "b": 40},
        "legend": {"orientation": "h"},
    }
    return {"data": traces, "layout": layout}


@functools.cache
def _plotly_bundle() -> str:
    """plotly.js as shipped with the plotly package (4.8 MB: read once per process)."""
    return str(get_plotlyjs())


def _plotly_script(plotlyjs: str) -> str:
    if plotlyjs == "inline":
        return f"<script>{_plotly_bundle()}</script>"
    return f'<script src="{html.escape(plotlyjs)}"></script>'


def _figures_script(figures: dict[str, Any]) -> str:
    """One script drawing every figure; "</" escaped so no text can end the script early."""
    payload = json.dumps(figures, allow_nan=False).replace("</", "<\\/")
    return (
        f"<script>const figures = {payload};\n"
        "for (const [id, f] of Object.entries(figures)) {\n"
        "  Plotly.newPlot(id, f.data, f.layout, {displaylogo: false, responsive: true});\n"
        "}</script>"
    )
