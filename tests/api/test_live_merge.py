"""The live window a late joiner gets first: frames merged, E's history kept (pure)."""

from __future__ import annotations

from trackbench.api.routers.live import merge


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
