"""`trackbench twin` as its own process over the real CAN stack: watchdog, e-stop, faults."""

from __future__ import annotations

import itertools
import time

import can
import pytest

from trackbench.bench.protocol import Decoded, Protocol

P = Protocol()


def exchange(
    bus: can.BusABC, seconds: float, torque_nm: float = 500.0, command_until: float = float("inf")
) -> list[tuple[float, Decoded]]:
    """Send MOTOR_CMD every 1 ms (until `command_until`) and record every frame with its time."""
    frames: list[tuple[float, Decoded]] = []
    start = next_send = time.perf_counter()
    k = 0
    while (now := time.perf_counter()) - start < seconds:
        if now >= next_send and now - start < command_until:
            k += 1
            bus.send(
                P.encode(
                    "MOTOR_CMD",
                    {
                        "MotorTorqueCmdLeft": torque_nm,
                        "MotorTorqueCmdRight": torque_nm,
                        "MotorEnable": 1,
                        "MotorCmdCounter": k % 16,
                    },
                )
            )
            next_send += 0.001
        msg = bus.recv(0.0005)
        if msg is not None:
            frames.append((time.perf_counter() - start, P.decode(msg)))
    return frames


def series(frames, name: str, signal: str) -> list[tuple[float, float]]:
    return [(t, f.signals[signal]) for t, f in frames if f.name == name]


def test_the_twin_sends_every_frame_at_its_dbc_rate(twin):
    bench = twin()
    frames = exchange(bench.bus(), 1.0)
    counts = {}
    for _, f in frames:
        counts[f.name] = counts.get(f.name, 0) + 1
    for name, expected in (
        ("MEAS_FAST_LEFT", 1000),
        ("CHAMBER", 1000),
        ("MEAS_SLOW_RIGHT", 100),
        ("BENCH_STATUS", 100),
        ("ESTOP_BENCH", 10),
    ):
        assert 0.8 * expected <= counts[name] <= 1.1 * expected, (name, counts[name])
    speed = series(frames, "MEAS_FAST_LEFT", "SpindleSpeedLeft")
    assert speed[-1][1] > speed[0][1] + 20  # 500 N·m on 97.5 kg·m² ≈ 49 rpm per second
    assert bench.stop()["rejected"] == {}


def test_watchdog_removes_motor_torque_within_50_ms_of_the_last_command(twin):
    bench = twin()
    frames = exchange(bench.bus(), 0.6, command_until=0.4)
    tripped = [t for t, f in frames if f.name == "BENCH_STATUS" and f.signals["BenchState"] == 3]
    assert tripped, "no safe torque off reported"
    # 50 ms watchdog, then at most one 10 ms status period and the link's latency
    assert tripped[0] - 0.4 <= 0.05 + 0.010 + 0.010
    feedback = series(frames, "MEAS_SLOW_LEFT", "MotorTorqueFbLeft")
    assert all(abs(v) < 1.0 for t, v in feedback if t > tripped[0] + 0.011)
    assert bench.stop()["watchdog_trips"] == 1


def test_bench_estop_button_sets_its_frame_removes_torque_and_brakes(twin):
    bench = twin("--fault", "kind=estop,at=0.3")
    frames = exchange(bench.bus(), 0.7)
    states = [f.signals["EStopPressed"] for _, f in frames if f.name == "ESTOP_BENCH"]
    # pressed within the window, and latched from then on (no timing bound: this VM stalls
    # processes for tens of ms now and then; docs/bench.md)
    assert 1 in states and all(states[states.index(1) :])
    pressure = series(frames, "MEAS_SLOW_LEFT", "LinePressureLeft")
    assert pressure[-1][1] > 2.5  # the e-stop brake pressure, 3 MPa, through the line lag
    assert bench.stop()["estops"] == 1


def test_dropped_frames_leave_a_gap_in_that_frame_only(twin):
    bench = twin("--fault", "kind=drop,target=MEAS_FAST_LEFT,at=0.2,duration=0.1")
    frames = exchange(bench.bus(), 0.5)
    left = [t for t, f in frames if f.name == "MEAS_FAST_LEFT"]
    right = [t for t, f in frames if f.name == "MEAS_FAST_RIGHT"]
    gap, start = max((b - a, a) for a, b in itertools.pairwise(left))
    assert gap >= 0.09
    # the right side kept sending through the left's gap (no timing bound: the machine is shared)
    assert sum(start < t < start + gap for t in right) >= 0.5 * gap / 0.001


def test_silence_stops_every_frame(twin):
    bench = twin("--fault", "kind=silence,at=0.2")
    frames = exchange(bench.bus(), 0.5)
    first_t = min(t for t, _ in frames)
    assert max(t for t, _ in frames) < first_t + 0.3


def test_frozen_and_spiked_sensors(twin):
    bench = twin(
        "--fault",
        "kind=freeze,target=SpindleSpeedLeft,at=0.2",
        "--fault",
        "kind=spike,target=BrakeTorqueRight,at=0.3,duration=0.003,value=3000",
    )
    frames = exchange(bench.bus(), 0.6)
    speed = [v for _, v in series(frames, "MEAS_FAST_LEFT", "SpindleSpeedLeft")]
    # frozen while the spindle accelerates: the last readings (the window ends ≥ 0.4 s after the
    # freeze, whatever this VM's stalls shift) all alike, after readings that changed
    assert len(set(speed[-50:])) == 1 and len(set(speed[:-50])) > 1
    torque = [v for _, v in series(frames, "MEAS_FAST_RIGHT", "BrakeTorqueRight")]
    assert max(torque) > 2900 and sorted(torque)[len(torque) // 2] < 100


@pytest.mark.parametrize(
    ("msg", "kind"),
    [
        (can.Message(arbitration_id=0x555, data=b"\x00" * 8, is_extended_id=False), "unknown_id"),
        (can.Message(arbitration_id=0x100, data=b"\x00", is_extended_id=False), "wrong_dlc"),
        (can.Message(arbitration_id=0x300, data=b"\xff" * 6, is_extended_id=False), "out_of_range"),
    ],
)
def test_bad_frames_are_counted_not_fatal(twin, msg, kind):
    bench = twin()
    bus = bench.bus()
    for _ in range(3):
        bus.send(msg)
    frames = exchange(bus, 0.3)
    assert frames and frames[-1][0] > 0.25  # still answering
    assert bench.stop()["rejected"] == {kind: 3}


def test_bad_fault_specification_exits_2(trackbench):
    done = trackbench("twin", "--fault", "kind=explode")
    assert done.returncode == 2 and "--fault" in done.stderr and done.stdout == ""
