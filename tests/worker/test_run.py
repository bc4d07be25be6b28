"""Running plans: the dry run, the e-stop, limits, and the worker and twin as separate processes."""

from __future__ import annotations

import json
import os
import signal
import time

import can
import numpy as np
import pytest

from trackbench.analysis.reference import load_measurement, reference_stop
from trackbench.analysis.stops import BRAKE_COMMANDS, analyse_run
from trackbench.bench.errors import BenchError
from trackbench.bench.protocol import Protocol
from trackbench.bench.twin_model import Axle, TwinModel, TwinParameters
from trackbench.worker.link import DirectLink
from trackbench.worker.loop import BenchLoop, LoopSettings
from trackbench.worker.plan import parse_plan
from trackbench.worker.recorder import COLUMN, Recorder
from trackbench.worker.run import BenchRun, dry_run
from trackbench.worker.safety import AlarmMonitor, Limit

# Over CAN on this shared 2-core machine a stall of the whole machine can outlast 20 ms; tests
# that are not about the link watchdog give it more room, so that they test what they name.
TOLERANT = LoopSettings(link_timeout_s=0.2)

SHORT = parse_plan(
    {
        "name": "short",
        "steps": [
            {"kind": "spin_up", "speed_rpm": 600, "settle_s": 0.2},
            {"kind": "brake", "pressure_mpa": 2.0},
            {"kind": "wait", "duration_s": 0.2},
        ],
    }
)


def direct_loop(plan, **settings) -> tuple[BenchLoop, list]:
    chunks: list = []
    loop_settings = LoopSettings(**settings)
    model = TwinModel(TwinParameters(axle=Axle(mode=loop_settings.axle)))
    return BenchLoop(
        plan, DirectLink(model), Recorder(lambda c: chunks.append(c.copy())), loop_settings
    ), chunks


def test_dry_run_of_a_short_plan_completes_through_the_safe_state():
    result = dry_run(SHORT)
    assert result.outcome == "completed"
    kinds = [(e.kind, e.cause) for e in result.events]
    assert kinds[:3] == [("step", "spin_up"), ("step", "brake"), ("step", "wait")]
    assert ("safe_state", "end") in kinds and kinds[-1][0] == "end"
    (stop,) = result.stops
    assert 0 < stop.first_sample < stop.last_sample <= len(result.data)
    assert stop.initial_speed_rpm == pytest.approx(600, abs=10)
    speed = result.data[:, COLUMN["speed_rpm_left"]]
    assert speed.max() > 590 and speed[-1] < 1.0
    # the run is simulated faster than real time
    assert result.duration_s > 5 * result.wall_s


def test_operator_estop_goes_to_the_safe_state_and_brakes_to_rest():
    loop, chunks = direct_loop(SHORT)
    t = 0.0
    while not loop.done:
        if loop.step_index == 1 and t > 0 and not loop._safe_since:
            loop.estop()
        loop.period(t)
        t += 0.001
    loop.recorder.flush()
    assert loop.outcome == "aborted"
    safe = [e for e in loop.events if e.kind == "safe_state"]
    assert [e.cause for e in safe] == ["operator"]
    data = np.concatenate(chunks)
    after = data[:, COLUMN["t_s"]] > safe[0].t_s + 0.002
    assert np.all(data[after, COLUMN["motor_cmd_nm_left"]] == 0.0)
    assert data[-1, COLUMN["speed_rpm_left"]] < 1.0


def test_a_critical_limit_aborts_the_run():
    loop, _ = direct_loop(SHORT)
    loop.alarms = AlarmMonitor((Limit("overspeed", "speed_rpm", 300.0, 400.0, 0.02, "rpm"),))
    t = 0.0
    while not loop.done:
        loop.period(t)
        t += 0.001
    assert loop.outcome == "aborted"
    causes = [(e.kind, e.cause) for e in loop.events]
    assert ("alarm", "overspeed") in causes and ("safe_state", "critical_limit") in causes


def test_a_plan_runs_end_to_end_over_can_in_separate_processes(twin):
    bench = twin()
    result = BenchRun(SHORT, TOLERANT, bench.config).collect()
    assert result.outcome == "completed", result.events
    assert result.pacing is not None and result.pacing.periods > 1000
    assert 0.2 < result.bus_load < 0.6
    assert result.rejected == {}
    assert len(result.stops) == 1
    stats = bench.stop()
    assert stats["rejected"] == {}


def test_runs_follow_each_other_on_one_twin_and_an_estop_run_leaves_it_usable(twin):
    """A run ends with the twin's drives off (e-stop latched, or the watchdog tripped when its
    worker went silent): the next run's first frames re-arm them."""
    bench = twin()
    stopped = BenchRun(SHORT, TOLERANT, bench.config)
    time.sleep(2.0)
    stopped.estop()
    assert stopped.collect().outcome == "aborted"
    for _ in range(2):
        result = BenchRun(SHORT, TOLERANT, bench.config).collect()
        assert result.outcome == "completed", result.events
    stats = bench.stop()
    assert stats["estops"] == 1 and stats["watchdog_trips"] >= 2


def test_lost_bench_frames_put_the_loop_in_the_safe_state_within_20_ms(twin):
    bench = twin("--fault", "kind=silence,at=1.0")
    result = BenchRun(SHORT, LoopSettings(), bench.config).collect()
    assert result.outcome == "aborted"
    (safe,) = [e for e in result.events if e.kind == "safe_state"]
    assert safe.cause == "link_lost"
    t = result.data[:, COLUMN["t_s"]]
    assert safe.value is not None and safe.value <= 0.022  # 20 ms, at most one period later
    assert t[-1] > safe.t_s


def test_killing_the_worker_makes_the_twin_remove_motor_torque_within_50_ms(twin):
    bench = twin()
    observer = bench.bus()
    protocol = Protocol()
    run = BenchRun(SHORT, TOLERANT, bench.config)
    last_command = tripped = None
    start = time.perf_counter()
    killed = False
    while time.perf_counter() - start < 20.0:
        msg = observer.recv(0.01)
        if msg is None:
            continue
        frame = protocol.decode(msg)
        now = time.perf_counter()
        if frame.name == "MOTOR_CMD" and not killed:
            last_command = now
            if now - start > 1.5:
                os.kill(run.process.pid, signal.SIGKILL)
                killed = True
        if killed and frame.name == "BENCH_STATUS" and frame.signals["BenchState"] == 3:
            tripped = now
            break
    run.process.join(5)
    assert killed and tripped is not None
    # 50 ms watchdog + one 10 ms status period + the loopback link
    assert tripped - last_command <= 0.075
    assert json.dumps(bench.stop()["watchdog_trips"]) == "1"


def test_the_bench_estop_frame_ends_the_run_in_the_safe_state(twin):
    bench = twin("--fault", "kind=estop,at=1.0")
    result = BenchRun(SHORT, TOLERANT, bench.config).collect()
    assert result.outcome == "aborted"
    assert [e.cause for e in result.events if e.kind == "safe_state"] == ["bench_estop"]
    assert result.data[-1, COLUMN["speed_rpm_left"]] < 1.0


def test_a_frozen_speed_sensor_is_caught_and_ends_in_the_safe_state(twin):
    bench = twin("--fault", "kind=freeze,target=SpindleSpeedLeft,at=1.0")
    result = BenchRun(SHORT, TOLERANT, bench.config).collect()
    (safe,) = [e for e in result.events if e.kind == "safe_state"]
    assert safe.cause == "sensor_stuck" and "speed_rpm_left" in safe.detail
    assert 1.0 + 0.05 <= safe.t_s <= 1.0 + 0.2


def test_a_short_torque_spike_is_no_alarm_and_bad_frames_are_counted(twin):
    bench = twin("--fault", "kind=spike,target=BrakeTorqueLeft,at=1.0,duration=0.005,value=9900")
    intruder = bench.bus()
    run = BenchRun(SHORT, TOLERANT, bench.config)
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


@pytest.mark.parametrize("period_s", [5e-5, 0.02])
def test_the_period_is_bounded(period_s):
    with pytest.raises(ValueError, match="period_s"):
        LoopSettings(period_s=period_s)


class _BrokenLink(DirectLink):
    """A link whose bus fails after `after` periods."""

    def __init__(self, model: TwinModel, after: int) -> None:
        super().__init__(model)
        self.after = after

    def read(self, now: float):
        self.after -= 1
        if self.after < 0:
            raise BenchError("the bus failed: connection reset")
        return super().read(now)


def test_a_failing_bus_ends_the_loop_with_the_cause_recorded_not_a_crash():
    chunks: list = []
    loop = BenchLoop(SHORT, _BrokenLink(TwinModel(), 500), Recorder(chunks.append), LoopSettings())
    t = 0.0
    while not loop.done:
        loop.period(t)
        t += 0.001
    assert loop.outcome == "aborted"
    assert [(e.kind, e.cause) for e in loop.events[-2:]] == [
        ("safe_state", "link_failed"),
        ("end", "link_failed"),
    ]


def test_trackbench_run_dry_run_json_and_bad_input(trackbench, tmp_path):
    plan = tmp_path / "short.json"
    plan.write_text(
        json.dumps(
            {
                "name": "short",
                "steps": [
                    {"kind": "spin_up", "speed_rpm": 600, "settle_s": 0.2},
                    {"kind": "brake"},
                ],
            }
        )
    )
    done = trackbench("run", "--plan", str(plan), "--dry-run", "--json")
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["outcome"] == "completed" and len(out["stops"]) == 1
    stop = out["stops"][0]
    assert set(stop["e_max"]) == {"left_torque", "right_torque", "speed", "chamber_torque"}
    assert stop["verdict"] == "pass" and stop["e_max"]["speed"] < 0.01
    assert set(out["loop"]) >= {"period_p50_us", "period_p99_us", "deadline_misses"}
    assert set(out["bus"]) >= {"load", "frames_per_s"}
    for args, word in (
        (["--plan", "nope"], "--plan"),
        (["--plan", "paper", "--bus", "bitrate=1"], "--bus"),
        (["--plan", str(plan), "--reference", str(tmp_path / "none.csv")], "--reference"),
    ):
        bad = trackbench("run", *args, "--dry-run")
        assert bad.returncode == 2 and word in bad.stderr and bad.stdout == "", (args, bad.stderr)


def test_an_imported_vehicle_measurement_is_the_reference(tmp_path):
    result = dry_run(SHORT)
    (window,) = result.stops
    rows = result.data[window.first_sample : window.last_sample]
    settings = LoopSettings()
    simulated = reference_stop(
        settings,
        window.step.road,
        2.0,
        window.initial_speed_rpm,
        rows[:, [COLUMN[n] for n in BRAKE_COMMANDS]],
    )
    path = tmp_path / "vehicle.csv"
    lines = ["stop,t_s,speed_rpm_left,speed_rpm_right,brake_torque_nm_left,brake_torque_nm_right"]
    lines += [
        f"1,{k * 0.001},{a},{b},{c},{d}"
        for k, (a, b, c, d) in enumerate(
            zip(
                simulated.speed_rpm_left,
                simulated.speed_rpm_right,
                simulated.brake_torque_nm_left,
                simulated.brake_torque_nm_right,
                strict=True,
            )
        )
    ]
    path.write_text("\n".join(lines))
    measured = load_measurement(str(path), {1: (window.step.road, 2.0)}, 0.001)
    imported = analyse_run(result.data, result.stops, settings, measured)[0]
    own = analyse_run(result.data, result.stops, settings)[0]
    for channel in ("left_torque", "right_torque", "speed"):
        assert imported.e_max[channel] == pytest.approx(own.e_max[channel], rel=0.05, abs=2e-4)
    assert imported.e_max["chamber_torque"] is None  # no T_d column: no chamber comparison
