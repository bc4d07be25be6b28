"""Live frames of running runs, fanned out to WebSocket subscribers.

The run manager's thread publishes one frame per worker chunk (40 ms at 1 kHz: 25 Hz), serialised
to JSON once there; the hub hands the text to the event loop, which puts it in every subscriber's
queue as (type, text). A slow subscriber loses its oldest frames, never slows the run. The last
`WINDOW_S` of frames are kept per run, so a late joiner first gets the recent window in one
message.
"""

from __future__ import annotations

import asyncio
import collections
import json
from typing import Any

WINDOW_S = 30.0  # issue 6: the live view holds the last 30 s of every channel
FRAME_RATE_HZ = 25.0  # worker.run.CHUNK_SAMPLES at 1 kHz
QUEUE_FRAMES = 100  # 5 s of frames per subscriber before the oldest are dropped


class LiveHub:
    def __init__(self) -> None:
        self._loop: asyncio.AbstractEventLoop | None = None
        self._subscribers: dict[int, set[asyncio.Queue[tuple[str, str]]]] = collections.defaultdict(
            set
        )
        self._recent: dict[int, collections.deque[dict[str, Any]]] = {}

    def bind(self, loop: asyncio.AbstractEventLoop) -> None:
        self._loop = loop

    # -- from the run manager's thread --------------------------------------------------------
    def publish(self, run_id: int, frame: dict[str, Any]) -> None:
        if self._loop is not None and not self._loop.is_closed():
            text = json.dumps(frame, allow_nan=False)
            self._loop.call_soon_threadsafe(self._fan_out, run_id, frame, text)

    # -- on the event loop ------------------------------------------------------------------
    def _fan_out(self, run_id: int, frame: dict[str, Any], text: str) -> None:
        recent = self._recent.setdefault(
            run_id, collections.deque(maxlen=int(WINDOW_S * FRAME_RATE_HZ))
        )
        if frame.get("type") == "frame":
            recent.append(frame)
        for queue in self._subscribers.get(run_id, ()):
            if queue.full():
                queue.get_nowait()
            queue.put_nowait((frame["type"], text))
        if frame.get("type") == "end":
            self._recent.pop(run_id, None)

    def subscribe(self, run_id: int) -> tuple[asyncio.Queue[tuple[str, str]], list[dict[str, Any]]]:
        """A queue of the run's next frames (JSON text) and the recent window (frames, oldest
        first)."""
        queue: asyncio.Queue[tuple[str, str]] = asyncio.Queue(QUEUE_FRAMES)
        self._subscribers[run_id].add(queue)
        return queue, list(self._recent.get(run_id, ()))

    def unsubscribe(self, run_id: int, queue: asyncio.Queue[tuple[str, str]]) -> None:
        subscribers = self._subscribers.get(run_id)
        if subscribers is not None:
            subscribers.discard(queue)
            if not subscribers:
                del self._subscribers[run_id]

    def subscribers(self, run_id: int) -> int:
        return len(self._subscribers.get(run_id, ()))
