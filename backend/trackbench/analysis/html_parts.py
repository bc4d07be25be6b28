"""The report's HTML pieces: values as an engineer reads them, escaped, and the tables they sit
in (analysis/report.py builds its sections from these)."""

from __future__ import annotations

import html
import json
import math
from collections.abc import Iterator, Mapping
from typing import Any

from trackbench.analysis.jsonable import jsonable


def readable(value: Any) -> str:
    """A value as an engineer reads it: None a dash, numbers short, structures as JSON."""
    if value is None:
        return "—"
    if isinstance(value, float):
        if math.isnan(value):
            return "—"
        return f"{value:.6g}".replace("inf", "∞")
    if isinstance(value, Mapping | list | tuple):
        return json.dumps(jsonable(value), ensure_ascii=False)
    return str(value)


def esc(value: Any) -> str:
    return html.escape(readable(value))


def html_table(headers: list[str], rows: list[list[str]], caption: str = "") -> str:
    """A table of already escaped cells (headers are escaped here)."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    thead = f"<thead><tr>{head}</tr></thead>" if any(headers) else ""
    body = "\n".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    cap = f"<caption>{caption}</caption>" if caption else ""
    return f"<table>{cap}{thead}\n<tbody>\n{body}\n</tbody></table>"


def flat(mapping: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(dotted key, value) of a mapping with mappings in it ("blending.retarder_only_above_rpm")."""
    for key, value in mapping.items():
        if isinstance(value, Mapping):
            yield from flat(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def pairs_table(mapping: Mapping[str, Any]) -> str:
    """A two-column table of a mapping, or a note when it is empty."""
    if not mapping:
        return "<p>None.</p>"
    return html_table(["", ""], [[esc(k), esc(v)] for k, v in flat(mapping)])


CALIBRATION_KEYS = ("state", "certificate", "calibrated_at", "due_at", "by", "gain", "offset")


def calibration_table(settings: Mapping[str, Any]) -> str:
    """Each sensor's calibration when the run launched (issue 18), or why there is none."""
    sensors: Mapping[str, Mapping[str, Any]] = settings.get("calibration") or {}
    if not sensors:
        return "<p>None recorded: a dry run, or a run launched before calibration records.</p>"
    rows = [[esc(name), *(esc(s.get(k)) for k in CALIBRATION_KEYS)] for name, s in sensors.items()]
    override = settings.get("calibration_override")
    note = f"<p>Launched past an overdue sensor: {esc(override)}</p>" if override else ""
    return html_table(["sensor", *CALIBRATION_KEYS], rows) + note


def truth_table(settings: Mapping[str, Any]) -> str:
    """How the twin's hardware differed from the nominal models in this run (bench/truth.py)."""
    if "twin" not in settings:
        return "<p>Not recorded: the run is older than the twin's truth (a nominal twin).</p>"
    if settings["twin"] is None:
        return (
            "<p>None set by the run: the bench's own hardware (or the twin on its own clock).</p>"
        )
    return pairs_table(settings["twin"])
