"""The report of a run: one printable HTML page, and the same content as JSON for the web app.

The HTML is self-contained by default (plotly.js inlined) because the bench PCs have no internet
and a report must still open from a USB stick years later. Every text from the run is escaped.
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from trackbench.analysis.figures import (
    PAPER_FIGURES_NOTE,
    PLOTS,
    figures_script,
    paper_figures,
    plotly_script,
    recorded_figure,
)
from trackbench.analysis.html_parts import (
    calibration_table,
    esc,
    html_table,
    pairs_table,
    readable,
    truth_table,
)
from trackbench.analysis.jsonable import jsonable
from trackbench.analysis.record import (
    ALARM_FIELDS,
    RunRecord,
    SampleDigest,
    bench_sha256,
    raw_sha256,
)
from trackbench.analysis.stop_result import ACCEPTANCE_LIMIT, CHANNELS, TABLE3, VERDICT_CHANNELS
from trackbench.contracts.verdict import run_verdict

LABELS = {
    "left_torque": "Left brake torque",
    "right_torque": "Right brake torque",
    "speed": "Speed",
    "chamber_torque": "Chamber torque",
}

CSS = (Path(__file__).with_name("report.css")).read_text(encoding="utf-8")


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
        "alarms": record.alarms,
        "summary": record.summary,
    }
    plain: dict[str, Any] = jsonable(content)
    return plain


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
        f"<title>{esc(title)}</title>\n<style>{CSS}</style>\n"
        f"{plotly_script(plotlyjs)}\n</head>\n<body>\n{body}\n"
        f"{figures_script(figures)}\n</body>\n</html>\n"
    )


def _with_table3(result: Mapping[str, Any]) -> dict[str, Any]:
    """The stop's entry with the paper's Table 3 figures for its road beside (None if none)."""
    return {**result, "table3": result.get("table3") or TABLE3.get(str(result.get("road")))}


def _limit(result: Mapping[str, Any]) -> float:
    return float(result.get("limit") or ACCEPTANCE_LIMIT)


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
        f"<h1>Run {esc(record.run_id)}: {esc(record.plan_name)} — {esc(record.status)}"
        f' <span class="verdict {mark}">{esc(overall)}</span></h1>\n{pairs_table(run)}'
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
        cell += f' <span class="note">{esc(note)}</span>'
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
                esc(result.get("road")),
                esc(result.get("pressure_mpa")),
                f"{_limit(result) * 100:.1f} %",
                *(_e_cell(result, c) for c in CHANNELS),
                f'<span class="{"pass" if stop_verdict == "pass" else "fail"}">'
                f"{esc(stop_verdict)}</span>",
            ]
        )
    caption = (
        "E_max per channel and stop (physics.md §5) against the stop's limit; beside it the "
        "paper's Table 3 figure for that road"
    )
    table = html_table(headers, rows, caption) if rows else "<p>No stop was compared.</p>"
    notes = "".join(
        f"<li>Stop {number}: {esc(result['attribution'])}</li>"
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


def _per_channel(mapping: Mapping[str, Any] | None, show: Any = readable) -> str:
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
                esc(r.get("reference", "nominal models")),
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
    table = html_table(headers, rows) if rows else "<p>No stop was compared.</p>"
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
    table = html_table(headers, rows) if rows else "<p>No stop was compared.</p>"
    return f'<h2 id="fidelity">Load-simulation fidelity</h2>\n{table}\n{_shaft_used(record)}'


def _shaft_used(record: RunRecord) -> str:
    """The shaft model the hard axle's controller ran on: identified at the first spin-up
    (loadsim.shaft_identification), or the configured one when no spin-up identified it."""
    found = [
        e for e in record.events if e.get("kind") == "identified" and e.get("cause") == "shaft"
    ]
    if found:
        when, what = esc(found[0].get("t_s")), esc(found[0].get("detail"))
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
        plan = html_table(
            ["#", *keys],
            [[str(i), *(esc(s.get(k)) for k in keys)] for i, s in enumerate(steps, start=1)],
        )
    else:
        plan = f"<p>{esc(steps)}</p>"
    vehicle = {k: v for k, v in record.vehicle.items() if k != "parameters"}
    parameters = pairs_table(record.vehicle.get("parameters") or {})
    shown = {k: v for k, v in record.settings.items() if k not in ("twin", "calibration")}
    settings = pairs_table(shown)
    return (
        f'<h2 id="configuration">Configuration</h2>\n<h3>Plan {esc(record.plan_name)}</h3>\n'
        f"{plan}\n<h3>Vehicle</h3>\n{pairs_table(vehicle)}\n<h4>Parameters</h4>\n{parameters}"
        f"\n<h3>Bench</h3>\n{pairs_table(record.bench)}\n<h3>Settings</h3>\n{settings}"
        f"\n<h3>The twin's truth</h3>\n{truth_table(record.settings)}"
        f"\n<h3>Calibration</h3>\n{calibration_table(record.settings)}"
    )


def _events(record: RunRecord) -> str:
    keys = ("t_s", "kind", "cause", "detail", "value")
    rows = [[esc(event.get(k)) for k in keys] for event in record.events]
    table = html_table(list(keys), rows) if rows else "<p>No alarms or events.</p>"
    alarms = [[esc(a.get(k)) for k in ALARM_FIELDS] for a in record.alarms]
    records = html_table(list(ALARM_FIELDS), alarms) if alarms else "<p>No alarm on the bench.</p>"
    return f'<h2 id="events">Alarms and events</h2>\n<h3>Alarm records</h3>\n{records}\n{table}'


def _summary(record: RunRecord) -> str:
    flat: dict[str, Any] = {}
    for key, value in record.summary.items():
        if isinstance(value, Mapping):
            flat.update({f"{key}.{k}": v for k, v in value.items()})
        else:
            flat[key] = value
    return f'<h2 id="loop">Loop and bus</h2>\n{pairs_table(flat)}'


def _plots(record: RunRecord) -> tuple[str, dict[str, Any]]:
    """The plots section and, per plot id, its plotly figure (data decimated by minmax)."""
    if record.data.shape[0] == 0:
        return '<h2 id="plots">Plots</h2>\n<p>No samples were recorded.</p>', {}
    figures: dict[str, Any] = {}
    divs = []
    for plot_id, title, channels in PLOTS:
        figures[plot_id] = recorded_figure(record.data, title, channels)
        divs.append(f'<figure><div id="{plot_id}" class="plot"></div></figure>')
    return '<h2 id="plots">Plots</h2>\n' + "\n".join(divs), figures


def _paper_views(record: RunRecord) -> tuple[str, dict[str, Any]]:
    """The section of the paper's Figs. 26–28, and their figures."""
    heading = '<h2 id="paper-figures">The paper\'s Figs. 26–28</h2>\n'
    figures = paper_figures(record)
    if not figures:
        return heading + "<p>No samples were recorded.</p>", {}
    divs = "\n".join(f'<figure><div id="{k}" class="plot"></div></figure>' for k in figures)
    return f"{heading}<p>{esc(PAPER_FIGURES_NOTE)}</p>\n{divs}", figures
