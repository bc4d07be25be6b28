"""Live frames of running runs, fanned out to WebSocket subscribers.

The run manager's thread publishes one frame per worker chunk (50 ms at 1 kHz: 20 Hz); the hub
hands it to the event loop, which puts it in every subscriber's queue. A slow subscriber loses
its oldest frames, never slows the run. The last `WINDOW_S` of frames are kept per run, so a late
joiner first gets the recent window in one message.
"""

from __future__ import annotations

import asyncio
import collections
from typing import Any

WINDOW_S = 30.0  # issue 6: the live view holds the last 30 s of every channel
FRAME_RATE_HZ = 20.0
QUEUE_FRAMES = 100  # 5 s of frames per subscriber before the oldest are dropped


class LiveHub:
    def __init__(self) -> None:
        self._loop: asyncio.AbstractEventLoop | None = None
        self._subscribers: dict[int, set[asyncio.Queue[dict[str, Any]]]] = collections.defaultdict(
            set
        )
        self._recent: dict[int, collections.deque[dict[str, Any]]] = {}

    def bind(self, loop: asyncio.AbstractEventLoop) -> None:
        self._loop = loop

    # -- from the run manager's thread --------------------------------------------------------
    def publish(self, run_id: int, frame: dict[str, Any]) -> None:
        if self._loop is not None and not self._loop.is_closed():
            self._loop.call_soon_threadsafe(self._fan_out, run_id, frame)

    # -- on the event loop ------------------------------------------------------------------
    def _fan_out(self, run_id: int, frame: dict[str, Any]) -> None:
        recent = self._recent.setdefault(
            run_id, collections.deque(maxlen=int(WINDOW_S * FRAME_RATE_HZ))
        )
        if frame.get("type") == "frame":
            recent.append(frame)
        for queue in self._subscribers.get(run_id, ()):
            if queue.full():
                queue.get_nowait()
            queue.put_nowait(frame)
        if frame.get("type") == "end":
            self._recent.pop(run_id, None)

    def subscribe(self, run_id: int) -> tuple[asyncio.Queue[dict[str, Any]], list[dict[str, Any]]]:
        """A queue of the run's next frames and the recent window (frames, oldest first)."""
        queue: asyncio.Queue[dict[str, Any]] = asyncio.Queue(QUEUE_FRAMES)
        self._subscribers[run_id].add(queue)
        return queue, list(self._recent.get(run_id, ()))

    def unsubscribe(self, run_id: int, queue: asyncio.Queue[dict[str, Any]]) -> None:
        subscribers = self._subscribers.get(run_id)
        if subscribers is not None:
            subscribers.discard(queue)
            if not subscribers:
                del self._subscribers[run_id]

    def subscribers(self, run_id: int) -> int:
        return len(self._subscribers.get(run_id, ()))
