"""`trackbench twin` as its own process over the real CAN stack: frames, e-stop, faults, watchdog.

The test drives the twin as a worker would. On the lockstep clock (`lockstep`) period k is the
k-th MOTOR_CMD, so frame counts and fault windows are exact on any host; the watchdog, whose
subject is the wall clock, runs the twin on its own clock (`realtime`).
"""

from __future__ import annotations

import itertools
import time

import can
import pytest

from trackbench.bench.protocol import Decoded, Protocol

pytestmark = pytest.mark.system

P = Protocol()
# a lockstep twin that has not answered in this much wall time is silent (it returns to its own
# clock after 1 s: LOCKSTEP_IDLE_S)
ANSWER_WAIT_S = 0.5
# the last of a period's answers in the twin's order (status first, then the DBC's order)
LAST_ANSWER = "CHAMBER"


def motor(bus: can.BusABC, k: int, torque_nm: float, enable: int = 1) -> None:
    values = {
        "MotorTorqueCmdLeft": torque_nm,
        "MotorTorqueCmdRight": torque_nm,
        "MotorEnable": enable,
        "MotorCmdCounter": k % 16,
    }
    bus.send(P.encode("MOTOR_CMD", values))


def lockstep(
    bus: can.BusABC, periods: int, torque_nm: float = 500.0, seed: int = 0
) -> list[tuple[float, Decoded]]:
    """Ask for lockstep, then `periods` MOTOR_CMDs, each after the previous one's answer; every
    frame with the twin's time (the period it came in). Stops at a period not answered."""
    clock = {"TwinClock": 1, "TwinPeriodUs": 1000, "TwinSeed": seed}
    bus.send(P.encode("TWIN_CLOCK", clock))
    frames: list[tuple[float, Decoded]] = []
    restarted = False
    for k in range(periods + 1):
        if k:
            motor(bus, k, torque_nm)
        end = time.perf_counter() + ANSWER_WAIT_S
        answered = False
        while not answered and (msg := bus.recv(max(end - time.perf_counter(), 0.0))):
            frame = P.decode(msg)
            restarted = restarted or (frame.name == "BENCH_STATUS" and frame.signals["Lockstep"])
            if restarted:
                frames.append((k * 0.001, frame))
                answered = frame.name == LAST_ANSWER and frame.signals["ChamberCounter"] == k % 16
        if not answered:
            break
    return frames


def realtime(
    bus: can.BusABC, seconds: float, torque_nm: float = 500.0, command_until: float = float("inf")
) -> list[tuple[float, Decoded]]:
    """Send MOTOR_CMD every 1 ms of wall time (until `command_until`) and record every frame."""
    frames: list[tuple[float, Decoded]] = []
    start = next_send = time.perf_counter()
    k = 0
    while (now := time.perf_counter()) - start < seconds:
        if now >= next_send and now - start < command_until:
            k += 1
            motor(bus, k, torque_nm)
            next_send += 0.001
        msg = bus.recv(0.0005)
        if msg is not None:
            frames.append((time.perf_counter() - start, P.decode(msg)))
    return frames


def series(frames, name: str, signal: str) -> list[tuple[float, float]]:
    return [(t, f.signals[signal]) for t, f in frames if f.name == name]


def count(frames, name: str) -> int:
    return sum(f.name == name for _, f in frames)


@pytest.mark.realtime
def test_the_twin_sends_every_frame_at_its_dbc_rate(twin):
    """1000 periods: each fast frame every period, the slow ones every tenth, the e-stop
    button's every hundredth (and each once more in the restart's full state)."""
    bench = twin()
    frames = lockstep(bench.bus(), 1000)
    for name, expected in (
        ("MEAS_FAST_LEFT", 1001),
        ("MEAS_FAST_RIGHT", 1001),
        ("CHAMBER", 1001),
        ("MEAS_SLOW_RIGHT", 101),
        ("HEARTBEAT_BENCH", 101),
        ("ESTOP_BENCH", 11),
    ):
        assert count(frames, name) == expected, name
    # the status: every tenth period, and at once when it changed (init → running)
    assert 101 <= count(frames, "BENCH_STATUS") <= 103
    speed = series(frames, "MEAS_FAST_LEFT", "SpindleSpeedLeft")
    assert speed[-1][1] > speed[0][1] + 40  # 500 N·m on 97.5 kg·m² ≈ 49 rpm per second
    assert bench.stop()["rejected"] == {}


def test_the_same_commands_and_seed_give_the_same_frames(twin):
    """At rest (so that the twin may restart) the frames differ only by the sensors' noise."""
    bench = twin()
    bus = bench.bus()
    runs = [[f.signals for _, f in lockstep(bus, 300, 0.0, seed)] for seed in (4, 4, 5)]
    assert len(runs[0]) > 300 and runs[0] == runs[1] and runs[2] != runs[0]
    assert bench.stop()["restarts"] == 3


def test_bench_estop_button_sets_its_frame_removes_torque_and_brakes(twin):
    bench = twin("--fault", "kind=estop,at=0.3,duration=0.2")
    bus = bench.bus()
    frames = lockstep(bus, 700)
    pressed = [(t, f.signals["EStopPressed"]) for t, f in frames if f.name == "ESTOP_BENCH"]
    # at once on the change, in the period the button went down, and latched from then on
    assert next(t for t, on in pressed if on) == pytest.approx(0.301)
    assert all(on for t, on in pressed if 0.301 < t < 0.5)
    status = series(frames, "BENCH_STATUS", "BenchState")
    assert all(state == 3 for t, state in status if t > 0.301)  # safe torque off
    pressure = series(frames, "MEAS_SLOW_LEFT", "LinePressureLeft")
    assert pressure[-1][1] > 2.5  # the e-stop brake pressure, 3 MPa, through the line lag
    # the button released at 0.5 s, the e-stop stays latched until the reset
    assert [on for t, on in pressed][-1] == 0 and set(latched(frames)[-10:]) == {1}
    reset(bus)  # refused: the test's ESTOP_WORKER 0 has not come yet (the button is up)
    estop(bus, 0)
    reset(bus)
    assert next_status(bus)["FaultEStop"] == 0  # in lockstep, reported at once
    stats = bench.stop()
    assert (stats["estops"], stats["resets"]) == (1, 1)


def estop(bus: can.BusABC, command: int) -> None:
    bus.send(
        P.encode(
            "ESTOP_WORKER", {"EStopCommand": command, "EStopCause": 1, "EStopWorkerCounter": 0}
        )
    )


def reset(bus: can.BusABC) -> None:
    bus.send(P.encode("ESTOP_RESET", {"EStopReset": 1, "EStopResetCounter": 0}))


def latched(frames) -> list[int]:
    return [v for _, v in series(frames, "BENCH_STATUS", "FaultEStop")]


def test_an_estop_latches_and_only_its_reset_clears_it(twin):
    """Not a cyclic ESTOP_WORKER 0, an enable toggle or a new run's restart: ESTOP_RESET."""
    bench = twin()
    bus = bench.bus()
    estop(bus, 1)
    assert set(latched(lockstep(bus, 50))) == {1}
    estop(bus, 0)
    for _ in range(2):  # a restart each time, and the drive enabled through the re-arm
        frames = lockstep(bus, 50, torque_nm=0.0)
        assert set(latched(frames)) == {1}
        assert {v for _, v in series(frames, "BENCH_STATUS", "BenchState")} == {3}
    reset(bus)
    assert set(latched(lockstep(bus, 50, torque_nm=0.0))) == {0}
    stats = bench.stop()
    assert (stats["estops"], stats["resets"], stats["refused_resets"]) == (1, 1, 0)


def test_a_reset_is_refused_while_an_estop_is_still_commanded(twin):
    bench = twin()
    bus = bench.bus()
    estop(bus, 1)
    reset(bus)  # the worker (or the service) still commands the e-stop
    assert set(latched(lockstep(bus, 50, torque_nm=0.0))) == {1}
    stats = bench.stop()
    assert (stats["resets"], stats["refused_resets"]) == (0, 1)


def next_status(bus: can.BusABC) -> dict[str, float]:
    """The next BENCH_STATUS on the bus (within ANSWER_WAIT_S)."""
    end = time.perf_counter() + ANSWER_WAIT_S
    while time.perf_counter() < end:
        msg = bus.recv(0.05)
        if msg is not None and (frame := P.decode(msg)).name == "BENCH_STATUS":
            return frame.signals
    raise AssertionError("no BENCH_STATUS")


def test_in_lockstep_an_estop_is_reported_at_once_between_steps(twin):
    """A worker that stops stepping (hung, say) does not delay the bench's e-stop status."""
    bench = twin()
    bus = bench.bus()
    lockstep(bus, 20, torque_nm=0.0)
    estop(bus, 1)
    status = next_status(bus)
    assert status["FaultEStop"] == 1 and status["Lockstep"] == 1


def test_dropped_frames_leave_a_gap_in_that_frame_only(twin):
    bench = twin("--fault", "kind=drop,target=MEAS_FAST_LEFT,at=0.2,duration=0.1")
    frames = lockstep(bench.bus(), 500)
    left = [t for t, f in frames if f.name == "MEAS_FAST_LEFT"]
    gap, start = max((b - a, a) for a, b in itertools.pairwise(left))
    # 100 periods from 0.2 s (± one at the window's far edge: 0.2 + 0.1 > 0.3 in floating point)
    assert start == pytest.approx(0.2) and gap == pytest.approx(0.1015, abs=0.0006)
    assert count(frames, "MEAS_FAST_RIGHT") == 501  # the right side kept sending


def test_silence_stops_every_frame(twin):
    bench = twin("--fault", "kind=silence,at=0.2")
    frames = lockstep(bench.bus(), 500)
    assert max(t for t, _ in frames) == pytest.approx(0.2)  # answered up to its silence


def test_frozen_and_spiked_sensors(twin):
    bench = twin(
        "--fault",
        "kind=freeze,target=SpindleSpeedLeft,at=0.2",
        "--fault",
        "kind=spike,target=BrakeTorqueRight,at=0.3,duration=0.003,value=3000",
    )
    frames = lockstep(bench.bus(), 600)
    speed = series(frames, "MEAS_FAST_LEFT", "SpindleSpeedLeft")
    # frozen from 0.2 s while the spindle accelerates; changing before
    assert len({v for t, v in speed if t > 0.2}) == 1
    assert len({v for t, v in speed if t <= 0.2}) > 100
    torque = series(frames, "MEAS_FAST_RIGHT", "BrakeTorqueRight")
    spiked = [t for t, v in torque if v > 2900]
    assert spiked == pytest.approx([0.301, 0.302, 0.303])  # 3 ms from 0.3 s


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
    frames = lockstep(bus, 300)
    assert max(t for t, _ in frames) == pytest.approx(0.3)  # still answering
    assert bench.stop()["rejected"] == {kind: 3}


@pytest.mark.realtime
def test_watchdog_removes_motor_torque_within_50_ms_of_the_last_command(twin):
    """Real-time behaviour, on the twin's own clock: it trips at its first period after 48 ms
    without a command (a period the host delayed allowed for), and the drive stays off."""
    bench = twin("--clock", "realtime")
    frames = realtime(bench.bus(), 0.6, command_until=0.4)
    tripped = [t for t, f in frames if f.name == "BENCH_STATUS" and f.signals["BenchState"] == 3]
    assert tripped, "no safe torque off reported"
    feedback = series(frames, "MEAS_SLOW_LEFT", "MotorTorqueFbLeft")
    assert all(abs(v) < 1.0 for t, v in feedback if t > tripped[0] + 0.011)
    stats = bench.stop()
    assert stats["watchdog_trips"] == 1
    assert 0.0475 <= stats["trip_silence_s"] <= 0.0485 + stats["trip_own_gap_s"]


@pytest.mark.realtime
def test_a_lockstep_twin_left_alone_returns_to_its_own_clock_with_torque_off(twin):
    """Its worker gone without a word: after 1 s without a command the twin runs on its own
    clock again, its drives in safe torque off, and reports so."""
    bench = twin()
    bus = bench.bus()
    lockstep(bus, 100)
    end = time.perf_counter() + 5.0
    state = None
    while time.perf_counter() < end and state != (3, 0):
        msg = bus.recv(0.1)
        if msg is not None and (frame := P.decode(msg)).name == "BENCH_STATUS":
            state = (frame.signals["BenchState"], frame.signals["Lockstep"])
    assert state == (3, 0)
    assert bench.stop()["watchdog_trips"] == 1


def test_bad_fault_specification_exits_2(trackbench):
    done = trackbench("twin", "--fault", "kind=explode")
    assert done.returncode == 2 and "--fault" in done.stderr and done.stdout == ""
