"""The report's figures as plotly JSON: the recorded channels (PLOTS) and the paper's
Figs. 26–28 (analysis/paper_views.py), each decimated by min/max to PLOT_POINTS (the report's
HTML and GET /runs/{id}/paper-figures draw them)."""

from __future__ import annotations

import functools
import html
import json
from collections.abc import Mapping
from typing import Any

import numpy as np
from plotly.offline import get_plotlyjs

from trackbench.analysis import paper_views as views
from trackbench.analysis.decimate import minmax
from trackbench.analysis.export import unit_of
from trackbench.analysis.jsonable import jsonable
from trackbench.analysis.record import RunRecord
from trackbench.contracts.channels import COLUMN
from trackbench.physics.brakes import with_blending

PLOT_POINTS = 2000  # per figure: enough for a page width, little enough for a browser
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
#: what the paper's Figs. 26–28 show on this bench (the report and the dashboard say it)
PAPER_FIGURES_NOTE = (
    "The paper finds the sum of the end torques twice the chamber torque (Fig. 26): its meter "
    "carries one brake's whole torque. On this bench each spindle has its own loading motor, and "
    "the axle between them carries only what one side passes to the other, about T_d; the sum "
    "goes to the motors and flywheels (docs/bench.md)."
)


def recorded_figure(data: np.ndarray, title: str, channels: tuple[str, ...]) -> dict[str, Any]:
    """A plotly figure of recorded `channels` against t_s; non-finite values leave gaps."""
    series = {name: data[:, COLUMN[name]] for name in channels}
    return _series_figure(data[:, 0], series, title, unit_of(channels[0]))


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
    x = jsonable(points[:, 0])
    traces = [
        {
            "type": "scatter",
            "mode": "lines",
            "name": name,
            "x": x,
            "y": jsonable(points[:, k]),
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


def plotly_script(plotlyjs: str) -> str:
    if plotlyjs == "inline":
        return f"<script>{_plotly_bundle()}</script>"
    return f'<script src="{html.escape(plotlyjs)}"></script>'


def figures_script(figures: dict[str, Any]) -> str:
    """One script drawing every figure; "</" escaped so no text can end the script early."""
    payload = json.dumps(figures, allow_nan=False).replace("</", "<\\/")
    return (
        f"<script>const figures = {payload};\n"
        "for (const [id, f] of Object.entries(figures)) {\n"
        "  Plotly.newPlot(id, f.data, f.layout, {displaylogo: false, responsive: true});\n"
        "}</script>"
    )
