"""WS /api/v1/runs/{id}/live: the run's live frames at 25 Hz.

First message `{"type": "window", …}`: the last 30 s merged into one frame (a late joiner sees the
recent past at once, E's history in `e_history`: t_s and one value per channel and frame), with
the run's status; then `{"type": "frame", …}` per worker chunk (t_s and
the plotted channels reduced to their min and max, the current E per channel, progress, new
events; a client that fell behind gets what it missed merged into one frame, at most the last
second of it) and `{"type": "end", …}` with the status and the Table 3 results. A run that is not
running sends its status and `end` at once. Log in first: the session cookie or `Authorization:
Bearer …` in the handshake; otherwise the socket closes with code 4401. A browser's handshake must
come from the service's own origin (api.security; otherwise 4403), and an open socket closes
with 4401 within RECHECK_S of its session or token ending (expired, revoked, logged out).
"""

from __future__ import annotations

import asyncio
import contextlib

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from trackbench.api.auth import websocket_principal
from trackbench.api.deps import Id
from trackbench.api.security import origin_allowed
from trackbench.service.live import merge
from trackbench.store.models import Run

router = APIRouter(tags=["live"])
UNAUTHORIZED = 4401
FORBIDDEN = 4403
NOT_FOUND = 4404
# issue 15: "within a few seconds" of a session ending; each check is one indexed lookup
RECHECK_S = 2.0


@router.websocket("/runs/{run_id}/live")
async def live(websocket: WebSocket, run_id: Id) -> None:
    if not origin_allowed(websocket.headers, websocket.app.state.settings.origins):
        await websocket.close(FORBIDDEN, "this socket comes from another site")
        return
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
    subscriber, recent = app.state.live.subscribe(run_id)
    try:
        running = app.state.manager.active(run_id) is not None
        await websocket.send_json(
            {"type": "window", "run_id": run_id, "status": status, **merge(recent)}
        )
        if not running:
            await websocket.send_json({"type": "end", "run_id": run_id, "status": status})
            return
        clock = asyncio.get_running_loop().time
        checked = clock()
        while True:
            try:
                kind, text = await asyncio.wait_for(subscriber.next(), RECHECK_S)
            except TimeoutError:
                kind, text = "", ""
            if clock() - checked >= RECHECK_S:
                checked = clock()
                if not await _still_a_reader(websocket):
                    await websocket.close(UNAUTHORIZED, "the session ended")
                    return
            if text:
                await websocket.send_text(text)
            if kind == "end":
                return
    except WebSocketDisconnect:
        pass
    finally:
        app.state.live.unsubscribe(run_id, subscriber)
        with contextlib.suppress(RuntimeError):  # already closed by the client
            await websocket.close()


async def _still_a_reader(websocket: WebSocket) -> bool:
    """Whether the handshake's credentials still stand for someone who may read."""
    who = await asyncio.to_thread(websocket_principal, websocket)
    return who is not None and who.may("read")
