"""WS /api/v1/agents/link: a bench agent's link to the service (issue 17, service/agents.py).

The handshake carries `Authorization: Bearer …`, a token of role `bench`: the token's name is the
bench's, so a bench PC can serve only its own bench, and revoking the token cuts it off (checked
every RECHECK_S). The agent's first message is its hello, `{"type": "hello", "axle", "bus",
"twin"}`; the answer `{"type": "welcome", "bench_id"}`. Then the agent sends its status once a
second and its runs' messages; the service sends orders (launch, order, estop, reset), an ack
per run message, and a ping every PING_S: an agent that hears nothing for its service timeout
stops its bench safely by itself. Close codes: 4401 no bench token, 4409 the name is one of this
service's own benches, 4400 a malformed message.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
from typing import Any

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from trackbench.api.auth import websocket_principal
from trackbench.api.routers.live import RECHECK_S, UNAUTHORIZED
from trackbench.contracts.wire import PING_S
from trackbench.service.accounts import Principal
from trackbench.service.agents import RemoteBench, Send, register

log = logging.getLogger(__name__)
router = APIRouter(tags=["agents"])
BAD_MESSAGE = 4400
CONFLICT = 4409


def _bench_token(who: Principal | None) -> bool:
    return who is not None and who.via == "token" and who.role == "bench" and who.may("bench")


@router.websocket("/agents/link")
async def agent_link(websocket: WebSocket) -> None:
    who = await asyncio.to_thread(websocket_principal, websocket)
    if who is None or not _bench_token(who):
        await websocket.close(UNAUTHORIZED, "a token of role bench only")
        return
    await websocket.accept()
    app, name = websocket.app, who.username.partition(":")[2]
    try:
        hello = await websocket.receive_json()
        if hello.get("type") != "hello":
            raise ValueError("the first message is the agent's hello")
        # the store, off the event loop: a slow commit must not hold every live client
        bench = await asyncio.to_thread(register, app.state.store, app.state.monitors, name, hello)
    except ValueError as exc:
        await websocket.close(CONFLICT if "own" in str(exc) else BAD_MESSAGE, str(exc)[:120])
        return
    except (KeyError, TypeError, WebSocketDisconnect):
        with contextlib.suppress(RuntimeError):
            await websocket.close(BAD_MESSAGE, "the hello names axle, bus and twin")
        return
    await _serve(websocket, bench)


async def _serve(websocket: WebSocket, bench: RemoteBench) -> None:
    """Orders out through one sender task (in the order given, from any thread), pings, the
    token rechecked; the agent's messages in, until either side closes."""
    loop = asyncio.get_running_loop()
    outbox: asyncio.Queue[dict[str, Any]] = asyncio.Queue()

    def send(message: dict[str, Any]) -> None:
        loop.call_soon_threadsafe(outbox.put_nowait, message)

    await websocket.send_json({"type": "welcome", "bench_id": bench.bench_id})
    bench.attach(send)
    tasks = [
        asyncio.create_task(_sender(websocket, outbox)),
        asyncio.create_task(_pinger(websocket, send)),
    ]
    try:
        while True:
            message = json.loads(await websocket.receive_text())
            bench.received(message)
    except WebSocketDisconnect:
        pass
    except (KeyError, TypeError, ValueError) as exc:
        log.warning("bench %s: malformed agent message: %s", bench.name, exc)
        with contextlib.suppress(RuntimeError):
            await websocket.close(BAD_MESSAGE, "a malformed message")
    finally:
        bench.detach(send)
        for task in tasks:
            task.cancel()


async def _sender(websocket: WebSocket, outbox: asyncio.Queue[dict[str, Any]]) -> None:
    with contextlib.suppress(WebSocketDisconnect, RuntimeError):
        while True:
            await websocket.send_text(json.dumps(await outbox.get()))


async def _pinger(websocket: WebSocket, send: Send) -> None:
    clock = asyncio.get_running_loop().time
    checked = clock()
    while True:
        await asyncio.sleep(PING_S)
        send({"type": "ping"})
        if clock() - checked >= RECHECK_S:
            checked = clock()
            if not _bench_token(await asyncio.to_thread(websocket_principal, websocket)):
                with contextlib.suppress(RuntimeError):
                    await websocket.close(UNAUTHORIZED, "the bench's token ended")
                return
