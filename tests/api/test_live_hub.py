"""The live window a late joiner gets first, and what a slow client is sent: frames merged,
E's history kept, a stale past dropped (pure; the subscriber on an event loop of its own)."""

from __future__ import annotations

import asyncio
import json

import pytest

from trackbench.service.live import STALE_S, Subscriber, merge

pytestmark = pytest.mark.system


def frame(t_s: list[float], e: dict[str, float | None], events: tuple[str, ...] = ()) -> dict:
    return {
        "t_s": t_s,
        "channels": {"speed_rpm_left": [1500.0 - t for t in t_s]},
        "e": e,
        "events": list(events),
        "progress": {"step": len(t_s)},
    }


def test_merge_concatenates_channels_and_keeps_the_newest_e_and_progress() -> None:
    merged = merge([frame([0.0, 0.04], {}), frame([0.08, 0.12], {"speed": 0.002}, ["alarm"])])
    assert merged["t_s"] == [0.0, 0.04, 0.08, 0.12]
    assert merged["channels"]["speed_rpm_left"] == [1500.0, 1499.96, 1499.92, 1499.88]
    assert merged["e"] == {"speed": 0.002} and merged["events"] == ["alarm"]
    assert merged["progress"] == {"step": 2}


def test_e_history_has_one_value_per_frame_and_none_before_a_channel_had_e() -> None:
    """Spin-up frames carry no E; braking frames do: E's past lines up with the frames' ends."""
    frames = [
        frame([0.0, 0.04], {}),
        frame([], {}),  # an empty frame has no time to stand at
        frame([0.08, 0.12], {"speed": 0.002, "left_torque": 0.01}),
        frame([0.16], {"speed": 0.003, "left_torque": None}),
    ]
    history = merge(frames)["e_history"]
    assert history == {
        "t_s": [0.04, 0.12, 0.16],
        "left_torque": [None, 0.01, None],
        "speed": [None, 0.002, 0.003],
    }


def test_an_empty_window_is_empty() -> None:
    merged = merge([])
    assert merged["t_s"] == [] and merged["e_history"] == {"t_s": []} and merged["e"] == {}


def live_frame(t_s: float) -> tuple[dict, str]:
    body = {"type": "frame", "wall_s": t_s, **frame([t_s - 0.02, t_s], {"speed": t_s / 1e3})}
    return body, json.dumps(body)


def test_a_client_that_keeps_up_gets_each_frame_as_it_was_serialised() -> None:
    async def scenario() -> list[tuple[str, str]]:
        subscriber, sent = Subscriber(), []
        for t in (0.04, 0.08):
            body, text = live_frame(t)
            subscriber.put(body, text)
            sent.append(await subscriber.next())
        return sent

    sent = asyncio.run(scenario())
    assert sent == [("frame", live_frame(0.04)[1]), ("frame", live_frame(0.08)[1])]


def test_a_slow_client_gets_what_it_missed_in_one_frame_never_more_than_a_second() -> None:
    """Two seconds of frames arrive while the client is busy: it is sent one frame with the
    last second of them (the older ones dropped as stale), then the end."""

    async def scenario() -> tuple[Subscriber, list[tuple[str, str]]]:
        subscriber = Subscriber()
        for k in range(1, 51):  # 25 Hz for 2 s
            subscriber.put(*live_frame(0.04 * k))
        subscriber.put({"type": "end"}, '{"type": "end"}')
        return subscriber, [await subscriber.next(), await subscriber.next()]

    subscriber, sent = asyncio.run(scenario())
    (kind, text), end = sent
    merged = json.loads(text)
    assert kind == "frame" and merged["type"] == "frame" and end == ("end", '{"type": "end"}')
    assert merged["t_s"][-1] == 2.0 and merged["wall_s"] == 2.0
    assert 2.0 - merged["t_s"][1] <= STALE_S  # nothing older than a second behind the newest
    assert len(merged["e_history"]["t_s"]) == 50 - subscriber.dropped
    assert subscriber.dropped == 24
