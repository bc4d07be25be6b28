"""A worker's messages across a bench agent's link (contracts/wire.py): through JSON text and
back, each one as it was, samples to the bit."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from trackbench.contracts.channels import CHANNELS
from trackbench.contracts.events import Event, EventKind, StopCause
from trackbench.contracts.messages import ChunkMessage, Failed, Finished, RunSummary, Started
from trackbench.contracts.plans import StopWindow
from trackbench.contracts.wire import decode, decode_rows, encode, encode_rows
from trackbench.pacing import PacingReport, Stalls
from trackbench.worker.plan import paper_plan

PLAN = paper_plan()


def across(message):  # type: ignore[no-untyped-def]
    """As the link carries it: JSON text (Python's json, NaN allowed, as Starlette sends it)."""
    return decode(json.loads(json.dumps(encode(message))), PLAN)


def test_samples_cross_to_the_bit_nan_and_infinity_included():
    rows = np.random.default_rng(1).normal(size=(40, len(CHANNELS))) * 1e3
    rows[3, 5], rows[7, 2], rows[9, 1] = math.nan, math.inf, -0.0
    back = decode_rows(encode_rows(rows))
    assert back.tobytes() == rows.tobytes()


def test_a_chunk_crosses_with_its_events_unrounded():
    rows = np.arange(40 * len(CHANNELS), dtype=float).reshape(40, -1) / 7
    events = [
        Event(0.0123456789, EventKind.ALARM, "overspeed", "3100 rpm", 3100.123456789),
        Event(0.02, EventKind.STEP, "brake"),
    ]
    back = across(ChunkMessage(rows, events, 1765900000.125))
    assert isinstance(back, ChunkMessage)
    assert np.array_equal(back.rows, rows) and back.events == events
    assert back.wall_s == 1765900000.125


def test_the_summary_crosses_with_its_stops_named_by_the_plan_and_its_loop_figures():
    pacing = PacingReport(
        periods=14_000,
        period_p50_us=1000.0,
        period_p99_us=1010.5,
        period_error_p99_us=12.0,
        latency_p99_us=30.0,
        deadline_misses=None,
        clock="lockstep",
        pace="max",
        stalls=Stalls(2, 0.05, 0.03),
        elapsed_s=3.5,
        scheduling="fifo:20",
    )
    stops = [StopWindow(1, PLAN.steps[1], 1200, 9800, 1499.5)]
    end = [Event(14.0, EventKind.END, StopCause.SERVICE_LOST, "the bench agent lost its service")]
    summary = RunSummary("aborted", end, stops, pacing, 0.31, 2000.0, {"crc": 2}, 0.002)
    back = across(Finished(summary))
    assert isinstance(back, Finished) and back.summary == summary
    assert back.summary.stops[0].step is PLAN.steps[1]


def test_started_and_failed_cross():
    assert across(Started(12.5)) == Started(12.5)
    assert across(Failed("no frame from the bench")) == Failed("no frame from the bench")


@pytest.mark.parametrize(
    "body",
    [
        {"kind": "chunk", "rows": "AAAA", "events": [], "wall_s": 0.0},  # 3 bytes: no whole value
        {"kind": "chunk", "rows": "!!!!", "events": [], "wall_s": 0.0},  # not base64
        {"kind": "surprise"},
        {"kind": "started"},
    ],
)
def test_a_malformed_message_is_refused(body):
    with pytest.raises((KeyError, ValueError)):
        decode(body, PLAN)
