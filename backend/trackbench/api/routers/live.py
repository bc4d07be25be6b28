"""WS /api/v1/runs/{id}/live: the run's live frames at 25 Hz.

First message `{"type": "window", …}`: the last 30 s merged into one frame (a late joiner sees the
recent past at once, E's history in `e_history`: t_s and one value per channel and frame), with
the run's status; then `{"type": "frame", …}` per worker chunk (t_s and
the plotted channels reduced to their min and max, the current E per channel, progress, new
events) and `{"type": "end", …}` with the status and the Table 3 results. A run that is not
running sends its status and `end` at once. Log in first: the session cookie or `Authorization:
Bearer …` in the handshake; otherwise the socket closes with code 4401.
"""

from __future__ import annotations

import asyncio
import contextlib
from typing import Any

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from trackbench.api.auth import websocket_principal
from trackbench.api.deps import Id
from trackbench.store.models import Run

router = APIRouter(tags=["live"])
UNAUTHORIZED = 4401
NOT_FOUND = 4404


def merge(frames: list[dict[str, Any]]) -> dict[str, Any]:
    """Consecutive frames as one: channels concatenated, the latest progress and E, and E as it
    was at each frame's last sample (`e_history`), so that a late joiner draws E's past too."""
    channels: dict[str, list[Any]] = {}
    t_s: list[Any] = []
    events: list[Any] = []
    for frame in frames:
        t_s += frame["t_s"]
        events += frame["events"]
        for name, values in frame["channels"].items():
            channels.setdefault(name, []).extend(values)
    stamped = [frame for frame in frames if frame["t_s"]]
    names = sorted({name for frame in stamped for name in frame.get("e", {})})
    history = {
        "t_s": [frame["t_s"][-1] for frame in stamped],
        **{name: [frame.get("e", {}).get(name) for frame in stamped] for name in names},
    }
    last = frames[-1] if frames else {}
    return {
        "t_s": t_s,
        "channels": channels,
        "events": events,
        "e": last.get("e", {}),
        "e_history": history,
        "progress": last.get("progress"),
    }


@router.websocket("/runs/{run_id}/live")
async def live(websocket: WebSocket, run_id: Id) -> None:
    who = await asyncio.to_thread(websocket_principal, websocket)
    if who is None or not who.may("read"):
        await websocket.close(UNAUTHORIZED, "log in first")
        return
    app = websocket.app
    with app.state.store.session() as s:
        run = s.get(Run, run_id)
        status = None if run is None else run.status
    if status is None:
        await websocket.close(NOT_FOUND, f"there is no run {run_id}")
        return
    await websocket.accept()
    queue, recent = app.state.live.subscribe(run_id)
    try:
        running = app.state.manager.active(run_id) is not None
        await websocket.send_json(
            {"type": "window", "run_id": run_id, "status": status, **merge(recent)}
        )
        if not running:
            await websocket.send_json({"type": "end", "run_id": run_id, "status": status})
            return
        while True:
            kind, text = await queue.get()
            await websocket.send_text(text)
            if kind == "end":
                return
    except WebSocketDisconnect:
        pass
    finally:
        app.state.live.unsubscribe(run_id, queue)
        with contextlib.suppress(RuntimeError):  # already closed by the client
            await websocket.close()
