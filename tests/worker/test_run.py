"""Running plans: the dry run, the e-stop, limits, and the worker and twin as separate processes.

Runs against the twin use the lockstep clock, so that they give the same numbers on any host;
the tests whose subject is real-time behaviour (the link watchdog, the twin's own watchdog) use
the realtime clock and state their bounds so that a stall of the host cannot break them.
"""

from __future__ import annotations

import os
import signal
import threading
import time

import can
import numpy as np
import pytest

from tests.plans import SHORT
from tests.watchdog import kill_mid_spin_up
from trackbench.bench.errors import BenchError
from trackbench.bench.protocol import Protocol
from trackbench.bench.truth import TwinTruth
from trackbench.bench.twin_model import TwinModel
from trackbench.contracts.channels import BENCH_COLUMNS, COLUMN
from trackbench.service.estop import EStopLine
from trackbench.worker.link import in_process_bench
from trackbench.worker.loop import BenchLoop
from trackbench.worker.plan import parse_plan
from trackbench.worker.recorder import Recorder
from trackbench.worker.run import BenchRun, RunResult, dry_run
from trackbench.worker.safety import AlarmMonitor, Limit, link_trip_age_s
from trackbench.worker.settings import LoopSettings

pytestmark = pytest.mark.system

REALTIME = LoopSettings(clock="realtime")
FAST = LoopSettings(pace="max")  # lockstep as fast as the CAN round trip allows


def lockstep_loop(plan, **settings) -> tuple[BenchLoop, list]:
    """A loop on the in-process wire, stepped by the test (period k at k·T)."""
    chunks: list = []
    loop_settings = LoopSettings(**settings)
    link, _ = in_process_bench(loop_settings.period_s, loop_settings.seed, TwinModel())
    return BenchLoop(plan, link, Recorder(lambda c: chunks.append(c.copy())), loop_settings), chunks


def run_to_end(loop: BenchLoop, before=lambda loop: None) -> None:
    k = 0
    while not loop.done:
        before(loop)
        loop.period(k * loop.settings.period_s)
        k += 1
    loop.recorder.flush()


def assert_same_run(a: RunResult, b: RunResult) -> None:
    """The same samples in every bench channel (bit for bit), the same events and stops."""
    assert a.outcome == b.outcome
    assert [e.as_json() for e in a.events] == [e.as_json() for e in b.events]
    np.testing.assert_array_equal(a.data[:, BENCH_COLUMNS], b.data[:, BENCH_COLUMNS])


def test_dry_run_of_a_short_plan_completes_through_the_safe_state():
    result = dry_run(SHORT)
    assert result.outcome == "completed"
    kinds = [(e.kind, e.cause) for e in result.events]
    assert kinds[:4] == [
        ("step", "spin_up"),
        ("identified", "shaft"),
        ("step", "brake"),
        ("step", "wait"),
    ]
    assert ("safe_state", "end") in kinds and kinds[-1][0] == "end"
    (stop,) = result.stops
    assert 0 < stop.first_sample < stop.last_sample <= len(result.data)
    assert stop.initial_speed_rpm == pytest.approx(600, abs=10)
    speed = result.data[:, COLUMN["speed_rpm_left"]]
    assert speed.max() > 590 and speed[-1] < 1.0
    np.testing.assert_allclose(np.diff(result.data[:, COLUMN["t_s"]]), 0.001, rtol=1e-9)


@pytest.mark.parametrize("scale", [0.5, 2.0])
def test_the_first_spin_up_identifies_the_twins_shaft_and_the_brake_step_uses_it(scale):
    """The twin's shaft half or twice as stiff as configured (its truth, unknown to the loop):
    the event reports k within 5 % of it, and the brake step's loop is built on that k."""
    settings = LoopSettings(twin=TwinTruth().with_changes({"shaft_stiffness_scale": scale}))
    link, _ = in_process_bench(settings.period_s, settings.seed, TwinModel(), settings.twin)
    loop = BenchLoop(SHORT, link, Recorder(lambda c: None), settings)
    pairs: list = []
    run_to_end(loop, lambda loop: pairs.append(loop._pair))
    truth = 2e5 * scale
    (event,) = [e for e in loop.events if e.kind == "identified"]
    assert event.value == pytest.approx(truth, rel=0.05) and "not used" not in event.detail
    assert loop.shaft.stiffness_nm_rad == event.value
    (pair,) = {id(p): p for p in pairs if p is not None}.values()
    assert pair.shaft is loop.shaft


def test_independent_sides_have_no_shaft_to_identify():
    result = dry_run(SHORT, LoopSettings(axle="independent"))
    assert result.outcome == "completed"
    assert not [e for e in result.events if e.kind == "identified"]


def test_the_dry_run_repeats_itself_and_the_seed_is_the_only_noise():
    first, again = dry_run(SHORT), dry_run(SHORT)
    assert_same_run(first, again)
    other = dry_run(SHORT, LoopSettings(seed=1))
    speed = COLUMN["speed_rpm_left"]
    assert not np.array_equal(first.data[:, speed], other.data[:, speed])


def test_the_dry_run_sees_the_dbc_scaling():
    """Every value crossed the link as a frame: speeds on the DBC's 0.01 rpm grid, brake
    torques on 0.02 N·m; the worker's own commands are recorded unquantised."""
    data = dry_run(SHORT).data
    for channel, lsb in (("speed_rpm_left", 0.01), ("brake_torque_nm_right", 0.02)):
        counts = data[:, COLUMN[channel]] / lsb
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    commands = data[:, COLUMN["motor_cmd_nm_left"]] / 0.5
    assert not np.allclose(commands, np.round(commands))


def test_operator_estop_goes_to_the_safe_state_and_brakes_to_rest():
    loop, chunks = lockstep_loop(SHORT)

    def estop_while_braking(loop):
        if loop.step_index == 1 and not loop._safe_since:
            loop.estop()

    run_to_end(loop, estop_while_braking)
    assert loop.outcome == "aborted"
    safe = [e for e in loop.events if e.kind == "safe_state"]
    assert [e.cause for e in safe] == ["operator"]
    data = np.concatenate(chunks)
    after = data[:, COLUMN["t_s"]] > safe[0].t_s + 0.002
    assert np.all(data[after, COLUMN["motor_cmd_nm_left"]] == 0.0)
    assert data[-1, COLUMN["speed_rpm_left"]] < 1.0


def test_an_estop_overrides_an_abort_under_way_and_is_recorded_with_its_source():
    """Abort, then e-stop 10 ms later: the teardown goes on with the e-stop bit set, the
    e-stop recorded, the outcome aborted; a later abort changes nothing."""
    loop, chunks = lockstep_loop(SHORT)
    orders = {"abort": None, "estop": None}

    def abort_then_estop(loop):
        t = loop.recorder.samples * 0.001
        if loop.step_index == 1 and orders["abort"] is None:
            loop.abort()
            orders["abort"] = t
        elif orders["abort"] is not None and orders["estop"] is None and t > orders["abort"] + 0.01:
            loop.estop()
            loop.abort()  # never replaces the e-stop
            orders["estop"] = t

    run_to_end(loop, abort_then_estop)
    safe = [(e.cause, e.t_s) for e in loop.events if e.kind == "safe_state"]
    assert [cause for cause, _ in safe] == ["abort", "operator"]
    assert loop.outcome == "aborted" and loop.events[-1].cause == "operator"
    data = np.concatenate(chunks)
    before, after = (data[:, COLUMN["t_s"]] < safe[1][1]), (data[:, COLUMN["t_s"]] > safe[1][1])
    assert data[after, COLUMN["pressure_cmd_mpa_left"]].min() > 0  # still braking to rest
    assert data[before, COLUMN["speed_rpm_left"]][-1] > 1.0 > data[-1, COLUMN["speed_rpm_left"]]


def test_an_estop_during_the_plans_end_makes_the_run_aborted():
    loop, _ = lockstep_loop(SHORT)

    def estop_after_the_end(loop):
        if loop._safe_cause == "end" and not loop.done:
            loop.estop()

    run_to_end(loop, estop_after_the_end)
    assert [e.cause for e in loop.events if e.kind == "safe_state"] == ["end", "operator"]
    assert loop.outcome == "aborted"


def test_a_critical_limit_aborts_the_run():
    loop, _ = lockstep_loop(SHORT)
    loop.alarms = AlarmMonitor((Limit("overspeed", "speed_rpm", 300.0, 400.0, 0.02, "rpm"),))
    run_to_end(loop)
    assert loop.outcome == "aborted"
    causes = [(e.kind, e.cause) for e in loop.events]
    assert ("alarm", "overspeed") in causes and ("safe_state", "critical_limit") in causes


def test_a_lockstep_run_over_can_gives_the_dry_runs_numbers_bit_for_bit(twin):
    """The transport adds nothing: the same frames through the hub, the twin's process and the
    DBC give the very samples of the in-process wire, run after run on one twin."""
    bench = twin()
    expected = dry_run(SHORT, FAST)
    for _ in range(2):
        result = BenchRun(SHORT, FAST, bench.config).collect()
        assert result.outcome == "completed", result.events
        assert_same_run(result, expected)
        assert result.pacing is not None and result.pacing.clock == "lockstep"
        assert result.pacing.periods == len(result.data)
        assert result.rejected == {}
        # the bus load the run's frames put on a bus at the bench's 1 kHz
        assert 0.40 < result.bus_load < 0.55
    stats = bench.stop()
    assert stats["rejected"] == {} and stats["restarts"] == 2


@pytest.mark.realtime
def test_a_host_stall_pauses_a_lockstep_run_and_changes_nothing(twin):
    """SIGSTOP of the twin for 0.3 s mid-run: on the realtime clock that is a lost link; in
    lockstep the worker waits, counts a stall, and the numbers are those of the dry run."""
    bench = twin()
    observer, protocol = bench.bus(), Protocol()
    settings = LoopSettings(seed=5)
    run = BenchRun(SHORT, settings, bench.config)
    commands = 0
    while commands < 1000:  # one second into the run
        msg = observer.recv(10.0)
        assert msg is not None, "the run never started"
        commands += protocol.decode(msg).name == "MOTOR_CMD"
    os.kill(bench.proc.pid, signal.SIGSTOP)
    time.sleep(0.3)
    os.kill(bench.proc.pid, signal.SIGCONT)
    result = run.collect()
    assert result.outcome == "completed", result.events
    assert_same_run(result, dry_run(SHORT, settings))
    assert result.pacing is not None and result.pacing.stalls.longest_s >= 0.25


@pytest.mark.realtime
def test_a_lockstep_twin_that_stops_answering_is_a_lost_link_after_1_s(twin):
    bench = twin("--fault", "kind=silence,at=1.0")
    result = BenchRun(SHORT, FAST, bench.config).collect()
    assert result.outcome == "aborted"
    (safe,) = [e for e in result.events if e.kind == "safe_state"]
    assert safe.cause == "link_lost" and safe.value is not None and safe.value >= 1.0
    assert safe.t_s == pytest.approx(1.0 + 0.001, abs=0.0015)  # the twin's time, not the host's


def test_a_twin_on_its_own_clock_refuses_lockstep_with_a_sentence(twin):
    bench = twin("--clock", "realtime")
    with pytest.raises(BenchError, match="did not take the lockstep clock"):
        BenchRun(SHORT, FAST, bench.config).collect()


def test_an_estop_latches_the_bench_until_its_reset_and_runs_follow_on_either_clock(twin):
    """A run e-stopped leaves the twin's e-stop latched: the next run refuses to start, on
    either clock, with a sentence; after the reset frame they run (the drives re-armed after
    the watchdog's trip at each run's end)."""
    bench = twin()
    stopped = BenchRun(SHORT, FAST, bench.config)
    time.sleep(2.0)
    stopped.estop()
    assert stopped.collect().outcome == "aborted"
    for settings in (REALTIME, FAST):
        with pytest.raises(BenchError, match="e-stop is latched: reset it first"):
            BenchRun(SHORT, settings, bench.config).collect()
    line = EStopLine(bench.config)
    assert line.reset() == ""
    line.close()
    # the realtime run's subject is the latch, not the watchdog: room for a host stall
    for settings in (LoopSettings(clock="realtime", link_timeout_s=0.2), FAST):
        result = BenchRun(SHORT, settings, bench.config).collect()
        assert result.outcome == "completed", result.events
    stats = bench.stop()
    assert stats["estops"] == 1 and stats["resets"] == 1


@pytest.mark.realtime
def test_lost_bench_frames_put_a_realtime_loop_in_the_safe_state_within_20_ms(twin):
    """Real-time behaviour: the loop trips at the first period whose frame age is past its
    threshold (20 ms less one and a half periods: `link_trip_age_s`); a period that the host
    delayed is allowed for (it trips at once when it runs)."""
    bench = twin("--fault", "kind=silence,at=1.0")
    result = BenchRun(SHORT, REALTIME, bench.config).collect()
    assert result.outcome == "aborted"
    (safe,) = [e for e in result.events if e.kind == "safe_state"]
    assert safe.cause == "link_lost" and safe.value is not None
    t = result.data[:, COLUMN["t_s"]]
    trip = int(np.searchsorted(t, safe.t_s))
    own_gap = t[trip] - t[trip - 1]
    threshold = link_trip_age_s(REALTIME.period_s, REALTIME.link_timeout_s)
    # not tripped in the period before: its frame age then was at most the threshold
    assert safe.value - own_gap <= threshold + 1e-6
    assert safe.value > threshold
    assert t[-1] > safe.t_s


@pytest.mark.realtime
def test_killing_the_worker_makes_the_twin_remove_motor_torque_within_50_ms(twin):
    """Real-time behaviour: the twin trips at the first period of its own after 48 ms of
    silence (its own period, delayed by the host, allowed for); an observer on the bus sees it."""
    bench = twin("--clock", "realtime")
    _, tripped = kill_mid_spin_up(bench.bus(), BenchRun(SHORT, REALTIME, bench.config))
    assert tripped is not None
    stats = bench.stop()
    assert stats["watchdog_trips"] == 1
    assert 0.0475 <= stats["trip_silence_s"] <= 0.0485 + stats["trip_own_gap_s"]


def test_the_bench_estop_frame_ends_the_run_in_the_safe_state(twin):
    bench = twin("--fault", "kind=estop,at=1.0")
    result = BenchRun(SHORT, FAST, bench.config).collect()
    assert result.outcome == "aborted"
    (safe,) = [e for e in result.events if e.kind == "safe_state"]
    assert safe.cause == "bench_estop"
    assert safe.t_s == pytest.approx(1.0, abs=0.003)  # the twin's time: the same on any host
    assert result.data[-1, COLUMN["speed_rpm_left"]] < 1.0


def test_a_frozen_speed_sensor_is_caught_and_ends_in_the_safe_state(twin):
    bench = twin("--fault", "kind=freeze,target=SpindleSpeedLeft,at=1.0")
    result = BenchRun(SHORT, FAST, bench.config).collect()
    (safe,) = [e for e in result.events if e.kind == "safe_state"]
    assert safe.cause == "sensor_stuck" and "speed_rpm_left" in safe.detail
    assert safe.t_s == pytest.approx(1.0 + 0.05, abs=0.003)  # frozen 50 ms, in the twin's time


def test_a_short_torque_spike_is_no_alarm_and_bad_frames_are_counted(twin):
    bench = twin("--fault", "kind=spike,target=BrakeTorqueLeft,at=1.0,duration=0.005,value=9900")
    intruder = bench.bus()
    run = BenchRun(SHORT, FAST, bench.config)
    protocol = Protocol()
    while (msg := intruder.recv(10.0)) is not None and protocol.decode(msg).name != "MOTOR_CMD":
        pass  # until the worker is on the bus
    for arbitration_id, data in ((0x555, b"\x00" * 8), (0x110, b"\x00")):
        intruder.send(can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=False))
    result = run.collect()
    assert result.outcome == "completed"
    assert not [e for e in result.events if e.kind == "alarm"]
    assert result.rejected == {"unknown_id": 1, "wrong_dlc": 1}


def test_a_brake_step_needs_its_entry_speed():
    plan = parse_plan({"steps": [{"kind": "brake", "pressure_mpa": 1.0}]})
    result = dry_run(plan)
    assert result.outcome == "aborted"
    (safe,) = [e for e in result.events if e.kind == "safe_state"]
    assert "entry needs the spindles above 0 rpm" in safe.detail


@pytest.mark.parametrize(
    ("field", "value"),
    [("period_s", 5e-5), ("period_s", 0.02), ("clock", "wall"), ("pace", "slow"), ("seed", -1)],
)
def test_loop_settings_are_checked(field, value):
    with pytest.raises(ValueError, match=field):
        LoopSettings(**{field: value})


class _BrokenLink:
    """A link whose bus fails after `after` periods."""

    def __init__(self, after: int) -> None:
        self.link, _ = in_process_bench(0.001, 0, TwinModel())
        self.after = after

    def read(self, now: float):
        self.after -= 1
        if self.after < 0:
            raise BenchError("the bus failed: connection reset")
        return self.link.read(now)

    def write(self, commands, now: float) -> None:
        self.link.write(commands, now)

    def close(self) -> None:
        self.link.close()


def test_a_failing_bus_ends_the_loop_with_the_cause_recorded_not_a_crash():
    chunks: list = []
    loop = BenchLoop(SHORT, _BrokenLink(500), Recorder(chunks.append), LoopSettings())
    run_to_end(loop)
    assert loop.outcome == "aborted"
    assert [(e.kind, e.cause) for e in loop.events[-2:]] == [
        ("safe_state", "link_failed"),
        ("end", "link_failed"),
    ]


def test_an_order_from_the_parent_reaches_a_lockstep_run(twin):
    bench = twin()
    run = BenchRun(SHORT, LoopSettings(), bench.config)
    threading.Timer(2.5, run.abort).start()
    result = run.collect()
    assert result.outcome == "aborted"
    assert [e.cause for e in result.events if e.kind == "safe_state"] == ["abort"]
