"""A worker's messages as JSON, for a bench agent's link to the service (issue 17).

The same `WorkerMessage`s a local worker hands its service through a queue cross the network
from an agent: `encode` gives a JSON object, `decode` the message back. Samples travel as their
float64 bytes (little-endian, base64): exact, the same `raw_sha256` on both sides. JSON and
not pickle, which would run whatever a compromised bench PC sent. A stop's plan step is not
sent: the service has the plan, and the step's index names it.
"""

from __future__ import annotations

import base64
from dataclasses import asdict
from typing import Any

import numpy as np

from trackbench.contracts.channels import CHANNELS
from trackbench.contracts.events import Event, EventKind
from trackbench.contracts.messages import (
    ChunkMessage,
    Failed,
    Finished,
    RunSummary,
    Started,
    WorkerMessage,
)
from trackbench.contracts.plans import Plan, StopWindow
from trackbench.pacing import PacingReport, Stalls

ROWS_DTYPE = "<f8"
# the link's timing, both ends: the service pings every PING_S; an agent that hears nothing for
# SERVICE_TIMEOUT_S (assumption: four pings) stops its run safely (the twin's lockstep link
# timeout is 1 s as well)
PING_S = 0.25
SERVICE_TIMEOUT_S = 1.0


def encode_rows(rows: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(rows, ROWS_DTYPE).tobytes()).decode("ascii")


def decode_rows(text: str) -> np.ndarray:
    """Rows × CHANNELS back from `encode_rows`; ValueError when the bytes are not whole rows."""
    flat = np.frombuffer(base64.b64decode(text, validate=True), ROWS_DTYPE)
    if flat.size % len(CHANNELS):
        raise ValueError(f"{flat.size} values are not rows of {len(CHANNELS)} channels")
    return flat.reshape(-1, len(CHANNELS)).astype(float)


def _event(e: dict[str, Any]) -> Event:
    value = e.get("value")
    return Event(
        float(e["t_s"]),
        EventKind(e["kind"]),
        str(e["cause"]),
        str(e.get("detail", "")),
        None if value is None else float(value),
    )


def _event_json(e: Event) -> dict[str, Any]:
    """Event.as_json without its rounding: the service stores what the worker recorded."""
    return {
        "t_s": e.t_s,
        "kind": str(e.kind),
        "cause": str(e.cause),
        "detail": e.detail,
        "value": e.value,
    }


def _summary_json(summary: RunSummary) -> dict[str, Any]:
    return {
        "outcome": summary.outcome,
        "events": [_event_json(e) for e in summary.events],
        "stops": [
            [w.step_index, w.first_sample, w.last_sample, w.initial_speed_rpm]
            for w in summary.stops
        ],
        "pacing": None if summary.pacing is None else asdict(summary.pacing),
        "bus_load": summary.bus_load,
        "frames_per_s": summary.frames_per_s,
        "rejected": summary.rejected,
        "link_lag_s": summary.link_lag_s,
    }


def _summary(d: dict[str, Any], plan: Plan) -> RunSummary:
    pacing = d.get("pacing")
    return RunSummary(
        outcome=d["outcome"],
        events=[_event(e) for e in d["events"]],
        stops=[
            StopWindow(int(k), plan.steps[int(k)], int(first), int(last), float(speed))
            for k, first, last, speed in d["stops"]
        ],
        pacing=None
        if pacing is None
        else PacingReport(**(pacing | {"stalls": Stalls(**pacing["stalls"])})),
        bus_load=d.get("bus_load"),
        frames_per_s=d.get("frames_per_s"),
        rejected={str(k): int(v) for k, v in d.get("rejected", {}).items()},
        link_lag_s=float(d.get("link_lag_s", 0.0)),
    )


def encode(message: WorkerMessage) -> dict[str, Any]:
    if isinstance(message, Started):
        return {"kind": "started", "wall_s": message.wall_s}
    if isinstance(message, ChunkMessage):
        return {
            "kind": "chunk",
            "rows": encode_rows(message.rows),
            "events": [_event_json(e) for e in message.events],
            "wall_s": message.wall_s,
        }
    if isinstance(message, Finished):
        return {"kind": "finished", "summary": _summary_json(message.summary)}
    return {"kind": "failed", "reason": message.reason}


def decode(d: dict[str, Any], plan: Plan) -> WorkerMessage:
    """The message `encode` made, for a run of `plan`; KeyError / ValueError when malformed."""
    kind = d["kind"]
    if kind == "started":
        return Started(float(d["wall_s"]))
    if kind == "chunk":
        events = [_event(e) for e in d["events"]]
        return ChunkMessage(decode_rows(d["rows"]), events, float(d["wall_s"]))
    if kind == "finished":
        return Finished(_summary(d["summary"], plan))
    if kind == "failed":
        return Failed(str(d["reason"]))
    raise ValueError(f"no worker message is of kind {kind!r}")
