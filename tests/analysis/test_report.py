"""The run report: Table 3 with pass/fail, configuration, events, offline plots, JSON twin."""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser

import numpy as np
import pytest
from plotly.offline import get_plotlyjs

from trackbench.analysis.figures import PLOT_POINTS
from trackbench.analysis.record import RunRecord, raw_sha256
from trackbench.analysis.report import report_html, report_json, verdict
from trackbench.analysis.stop_result import TABLE3
from trackbench.contracts.channels import CHANNELS, COLUMN

HOSTILE = "</script><script>alert('x')</script> & <b>"
VOID = {"meta", "br", "hr", "img", "input", "link", "col", "wbr"}


def stop(road: str, pressure: float, left: float | None, **extra: object) -> dict[str, object]:
    entry: dict[str, object] = {
        "road": road,
        "pressure_mpa": pressure,
        "e_max": {"left_torque": left, "right_torque": 0.02, "speed": 0.01, "chamber_torque": 0.2},
        "rms_error": {"left_torque": 3.0, "right_torque": 2.0, "speed": 1.0, "chamber_torque": 9.0},
        "difference_rms": {"chamber_torque": 12.34},
        "difference_peak": {"chamber_torque": 41.6},
        "verdict": "pass" if left is not None and left < 0.05 else "fail",
        "limit": 0.05,
        "table3": TABLE3.get(road),
        "notes": {},
    }
    entry.update(extra)
    return entry


def samples(n: int = 30_000) -> np.ndarray:
    rng = np.random.default_rng(3)
    data = rng.normal(size=(n, len(CHANNELS)))
    data[:, 0] = np.arange(n) * 0.001
    data[777, COLUMN["brake_torque_nm_left"]] = 5000.0  # a spike the plot must keep
    data[:, COLUMN["radius_m"]][:1000] = np.inf  # straight at first
    return data


def record(**changes: object) -> RunRecord:
    fields: dict[str, object] = {
        "run_id": 17,
        "plan_name": "paper",
        "plan": {
            "name": "paper",
            "steps": [
                {"kind": "spin_up", "speed_rpm": 1500.0},
                {"kind": "brake", "road": "horizontal", "pressure_mpa": 1.0},
            ],
        },
        "vehicle": {"name": "T-72", "version": 2, "parameters": {"mass_kg": 41500.0}},
        "bench": {"name": "bench 1", "axle": "rigid"},
        "settings": {"variant": "d", "period_s": 0.001},
        "status": "completed",
        "operator": "ana",
        "created_at": "2024-05-01T10:00:00+00:00",
        "started_at": "2024-05-01T10:00:02+00:00",
        "ended_at": "2024-05-01T10:00:32+00:00",
        "results": [
            stop("horizontal", 1.0, 0.012),
            stop("longitudinal", 2.5, 0.081),
            stop(
                "lateral",
                4.0,
                None,
                notes={"left_torque": "reference within sensor noise throughout"},
            ),
        ],
        "events": [
            {"t_s": 12.5, "kind": "alarm", "cause": "disc_temp", "detail": "", "value": 412.0},
            {"t_s": 30.0, "kind": "end", "cause": "plan", "detail": "", "value": None},
        ],
        "summary": {"loop": {"period_p99_us": 1012.0}, "bus": {"load": float("nan")}},
        "data": samples(),
    }
    fields.update(changes)
    return RunRecord(**fields)  # type: ignore[arg-type]


class Document(HTMLParser):
    """Checks nesting; collects script tags and the text of every table row."""

    def __init__(self) -> None:
        super().__init__()
        self.open: list[str] = []
        self.errors: list[str] = []
        self.scripts: list[dict[str, str | None]] = []
        self.rows: list[list[str]] = []
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        if tag == "script":
            self.scripts.append(dict(attrs))
        if tag == "tr":
            self.rows.append([])
        if tag in ("td", "th"):
            self._cell = []
        if tag not in VOID:
            self.open.append(tag)

    def handle_endtag(self, tag):
        if not self.open or self.open[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.open[-1:] or 'nothing'}")
        else:
            self.open.pop()
        if tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append(" ".join("".join(self._cell).split()))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def parse(document: str) -> Document:
    parser = Document()
    parser.feed(document)
    parser.close()
    assert parser.errors == [] and parser.open == []
    return parser


@pytest.fixture(scope="module")
def inline() -> str:
    return report_html(record())


def figures(document: str) -> dict[str, dict]:
    match = re.search(r"const figures = (.*?);\n", document, re.S)
    assert match
    return json.loads(match.group(1))


def test_the_document_parses_and_is_titled_with_run_plan_status_and_verdict(inline):
    parse(inline)
    assert inline.startswith("<!DOCTYPE html>")
    title = re.search("<title>(.*)</title>", inline)
    assert title and title.group(1) == "Run 17: paper — completed, fail"


def test_table3_has_each_stop_with_pass_fail_and_the_papers_figures(inline):
    rows = {row[1]: row for row in parse(inline).rows if len(row) == 9 and row[0].isdigit()}
    assert list(rows) == ["horizontal", "longitudinal", "lateral"]
    horizontal = rows["horizontal"]
    assert horizontal[2] == "1" and horizontal[3] == "5.0 %"
    assert horizontal[4] == "1.20 % pass paper 1.7 %"
    assert horizontal[5] == "2.00 % pass paper 1.6 %"
    assert horizontal[6] == "1.00 % pass paper 0.9 %"
    # chamber torque: reported, no pass/fail, and in N·m (a relative E over a small T_d)
    assert horizontal[7] == "20.00 % over limit RMS 12.3 N·m, peak 42 N·m"
    assert horizontal[8] == "pass"
    assert rows["longitudinal"][4] == "8.10 % fail paper 2.3 %"
    assert rows["longitudinal"][8] == "fail"
    lateral = rows["lateral"]
    assert lateral[4] == "— fail paper 3.5 % reference within sensor noise throughout"
    assert lateral[8] == "fail"


def test_configuration_events_and_figures_are_listed(inline):
    rows = parse(inline).rows
    assert ["1", "spin_up", "1500", "—", "—"] in rows  # plan steps
    assert ["mass_kg", "41500"] in rows and ["axle", "rigid"] in rows
    assert ["variant", "d"] in rows
    assert ["12.5", "alarm", "disc_temp", "", "412"] in rows
    assert ["loop.period_p99_us", "1012"] in rows and ["bus.load", "—"] in rows
    assert ["Raw data SHA-256", raw_sha256(record().data)] in rows


@pytest.mark.parametrize(
    ("events", "axle", "says"),
    [
        (
            [{"t_s": 3.2, "kind": "identified", "cause": "shaft", "detail": "k = 99", "value": 1}],
            "rigid",
            "The shaft, identified at 3.2 s: k = 99.",
        ),
        ([], "rigid", "The shaft as configured: no spin-up identified it in this run."),
        ([], "independent", "Independent sides: no shaft between them."),
    ],
)
def test_the_report_says_which_shaft_the_controller_ran_on(events, axle, says):
    document = report_html(record(events=events, bench={"name": "b", "axle": axle}), "x.js")
    assert says in document


def test_all_text_is_escaped():
    run = record(
        plan_name=HOSTILE,
        operator=HOSTILE,
        vehicle={"name": HOSTILE, "version": 1, "parameters": {HOSTILE: HOSTILE}},
        events=[{"t_s": 1.0, "kind": "alarm", "cause": HOSTILE, "detail": HOSTILE, "value": 1.0}],
        results=[stop(HOSTILE, 1.0, 0.01, notes={"left_torque": HOSTILE})],
    )
    document = report_html(run, plotlyjs="/static/plotly.min.js")
    assert HOSTILE not in document and "<b>" not in document
    assert "&lt;/script&gt;&lt;script&gt;alert(&#x27;x&#x27;)" in document
    parsed = parse(document)
    assert len(parsed.scripts) == 2  # plotly.js and the figures: no injected one
    assert any(HOSTILE in cell for row in parsed.rows for cell in row)  # shown as text


def test_inline_mode_loads_nothing_from_the_network(inline):
    scripts = parse(inline).scripts
    assert scripts and all(script.get("src") is None for script in scripts)
    assert not re.search(r"<script[^>]*src=", inline)
    assert not re.search(r"<link[^>]*href=", inline)
    bundle = get_plotlyjs()
    assert bundle in inline  # plotly.js itself is in the file
    ours = inline.replace(bundle, "")
    assert "https://" not in ours and "http://" not in ours and "cdn" not in ours.lower()


def test_url_mode_references_the_served_script():
    document = report_html(record(), plotlyjs="/static/plotly.min.js?v=1&x=2")
    scripts = parse(document).scripts
    assert [s.get("src") for s in scripts] == ["/static/plotly.min.js?v=1&x=2", None]
    assert 'src="/static/plotly.min.js?v=1&amp;x=2"' in document
    assert "https://" not in document and "cdn" not in document
    assert len(document) < 1_000_000


def test_plots_are_decimated_and_keep_the_peaks(inline):
    plots = figures(inline)
    assert list(plots) == [
        "plot-torque",
        "plot-chamber",
        "plot-speed",
        "plot-radius",
        "fig-26",
        "fig-27",
        "fig-28",
    ]
    for plot_id, figure in plots.items():
        assert f'id="{plot_id}"' in inline
        for trace in figure["data"]:
            assert len(trace["x"]) == len(trace["y"]) <= PLOT_POINTS
    torque = {t["name"]: t["y"] for t in plots["plot-torque"]["data"]}
    assert max(torque["brake_torque_nm_left"]) == 5000.0
    speed = [t["name"] for t in plots["plot-speed"]["data"]]
    assert speed == ["speed_rpm_left", "speed_rpm_right", "target_rpm_left", "target_rpm_right"]
    radius = plots["plot-radius"]["data"][0]["y"]
    assert radius[0] is None and None not in radius[-100:]  # ∞ is a gap, not a point


def test_print_css_hides_the_nav_and_keeps_tables_whole(inline):
    style = inline.split("<style>", 1)[1].split("</style>", 1)[0]
    printed = style.split("@media print", 1)[1]
    assert "nav { display: none" in printed and "break-inside: avoid" in printed


def test_a_run_without_samples_or_stops_still_reports():
    run = record(data=np.empty((0, len(CHANNELS))), results=[], status="aborted", events=[])
    document = report_html(run, plotlyjs="/p.js")
    parse(document)
    assert "No samples were recorded" in document and "No stop was compared" in document
    assert "No alarms or events" in document
    assert figures(document) == {}


@pytest.mark.parametrize(
    ("status", "left", "expected"),
    [
        ("completed", [0.01, 0.02], "pass"),
        ("completed", [0.01, 0.09], "fail"),
        ("aborted", [0.01, 0.09], "fail"),
        ("interrupted", [0.01], "incomplete"),
        ("completed", [], "no verdict"),
    ],
)
def test_overall_verdict(status, left, expected):
    results = [stop("horizontal", 1.0, e) for e in left]
    assert verdict(record(status=status, results=results)) == expected


def test_report_json_is_strict_json_without_the_samples():
    run = record(results=[stop("horizontal", 1.0, 0.01, table3=None), stop("ice", 1.0, 0.01)])
    content = report_json(run)
    text = json.dumps(content, allow_nan=False)
    assert len(text) < 10_000  # no samples
    assert content["verdict"] == "pass"
    assert content["run"]["run_id"] == 17 and content["run"]["samples"] == 30_000
    assert content["run"]["raw_sha256"] == raw_sha256(run.data)
    assert content["configuration"]["plan"] == run.plan
    assert content["configuration"]["vehicle"]["parameters"] == {"mass_kg": 41500.0}
    assert content["configuration"]["bench"] == run.bench
    assert content["results"][0]["table3"] == TABLE3["horizontal"]  # filled in beside
    assert content["results"][1]["table3"] is None  # a road the paper did not run
    assert content["events"] == run.events
    assert content["summary"] == {"loop": {"period_p99_us": 1012.0}, "bus": {"load": None}}


def test_report_json_unwraps_numpy_values():
    run = record(settings={"period_s": np.float64(0.001), "gains": np.array([1.0, np.inf])})
    content = report_json(run)
    assert content["configuration"]["settings"] == {"period_s": 0.001, "gains": [1.0, None]}
    json.dumps(content, allow_nan=False)


def test_the_papers_figures_26_to_28_mark_the_stages_of_the_stops_only():
    """Spin-up (step 0) from 0 to 1500 rpm, then a stop (step 1) back to 0: Fig. 27's stage
    lines at the stop's start (stage 1), at 1000 and 500 rpm, none in the spin-up; Fig. 26 the
    sum beside twice
    the chamber torque; Fig. 28 T_d and R (R on the second axis)."""
    n = 6000
    data = np.zeros((n, len(CHANNELS)))
    data[:, 0] = np.arange(n) * 0.001
    data[:, COLUMN["step"]] = np.repeat([0.0, 1.0], n // 2)
    speed = np.concatenate([np.linspace(0.0, 1500.0, n // 2), np.linspace(1500.0, 0.0, n // 2)])
    for side in ("left", "right"):
        data[:, COLUMN[f"speed_rpm_{side}"]] = speed
        data[:, COLUMN[f"target_rpm_{side}"]] = speed
        data[n // 2, COLUMN[f"target_rpm_{side}"]] = np.nan  # the stop's first sample has none
    data[:, COLUMN["brake_torque_nm_left"]] = 100.0
    data[:, COLUMN["brake_torque_nm_right"]] = 300.0
    data[:, COLUMN["chamber_torque_nm"]] = 100.0
    plots = figures(report_html(record(data=data)))
    fig26 = {t["name"]: t["y"] for t in plots["fig-26"]["data"]}
    assert set(fig26["T_L + T_R"]) == {400.0} and set(fig26["2 × chamber torque"]) == {200.0}
    lines = [shape["x0"] for shape in plots["fig-27"]["layout"]["shapes"]]
    stop_at = lambda rpm: 3.0 + (1500.0 - rpm) / 1500.0 * 3.0  # noqa: E731
    assert lines == pytest.approx([3.001, stop_at(1000.0), stop_at(500.0)], abs=0.002)
    axes = {t["name"]: t["yaxis"] for t in plots["fig-28"]["data"]}
    assert axes == {"T_d/i_r": "y", "R (m, right axis)": "y2"}
