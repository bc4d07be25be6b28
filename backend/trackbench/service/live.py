"""Live frames of running runs, fanned out to WebSocket subscribers that may be slow.

The run manager's thread publishes one frame per worker chunk (40 ms at 1 kHz: 25 Hz), serialised
to JSON once there; the hub hands it to the event loop, which adds it to every subscriber's
pending frames. A subscriber is sent what it has not had yet when it is ready for more: one
frame as it was serialised, or everything pending merged into one frame (issue 11: a client
that cannot keep up gets fewer, larger frames, never a queue). Frames more than `STALE_S` older
than the newest pending one are dropped, so a client is never further behind the bench than
that plus its own drawing. A slow subscriber never slows the run. The last `WINDOW_S` of frames
are kept per run, so a late joiner first gets the recent window in one message.
"""

from __future__ import annotations

import asyncio
import collections
import json
from typing import Any

WINDOW_S = 30.0  # issue 6: the live view holds the last 30 s of every channel
FRAME_RATE_HZ = 25.0  # worker.run.CHUNK_SAMPLES at 1 kHz
STALE_S = 1.0  # issue 11: the page is never more than 1 s behind the bench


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


class Subscriber:
    """One client's frames not yet sent (with their JSON), at most STALE_S of them, and the
    run's end once it came."""

    def __init__(self) -> None:
        self._pending: collections.deque[tuple[dict[str, Any], str]] = collections.deque()
        self._end: str | None = None
        self._wake = asyncio.Event()
        self.dropped = 0  # frames dropped as stale, for the figures

    def put(self, frame: dict[str, Any], text: str) -> None:
        if frame["type"] == "end":
            self._end = text
        else:
            self._pending.append((frame, text))
            newest = _newest_t(frame)
            while len(self._pending) > 1 and newest - _newest_t(self._pending[0][0]) > STALE_S:
                self._pending.popleft()
                self.dropped += 1
        self._wake.set()

    async def next(self) -> tuple[str, str]:
        """("frame", text) of what is pending (merged if more than one), or ("end", text)."""
        while not self._pending and self._end is None:
            self._wake.clear()
            await self._wake.wait()
        if not self._pending:
            assert self._end is not None
            return "end", self._end
        if len(self._pending) == 1:
            return "frame", self._pending.popleft()[1]
        frames = [frame for frame, _ in self._pending]
        self._pending.clear()
        merged = {**frames[-1], **merge(frames)}
        return "frame", json.dumps(merged, allow_nan=False)


def _newest_t(frame: dict[str, Any]) -> float:
    times = frame.get("t_s") or [float("-inf")]
    return float(times[-1])


class LiveHub:
    def __init__(self) -> None:
        self._loop: asyncio.AbstractEventLoop | None = None
        self._subscribers: dict[int, set[Subscriber]] = collections.defaultdict(set)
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
        for subscriber in self._subscribers.get(run_id, ()):
            subscriber.put(frame, text)
        if frame.get("type") == "end":
            self._recent.pop(run_id, None)

    def subscribe(self, run_id: int) -> tuple[Subscriber, list[dict[str, Any]]]:
        """A subscriber to the run's next frames and the recent window (frames, oldest first)."""
        subscriber = Subscriber()
        self._subscribers[run_id].add(subscriber)
        return subscriber, list(self._recent.get(run_id, ()))

    def unsubscribe(self, run_id: int, subscriber: Subscriber) -> None:
        subscribers = self._subscribers.get(run_id)
        if subscribers is not None:
            subscribers.discard(subscriber)
            if not subscribers:
                del self._subscribers[run_id]

    def subscribers(self, run_id: int) -> int:
        return len(self._subscribers.get(run_id, ()))
