"""The worker's view of the bench: measurements in, commands out, on either of two clocks.

`CanLink` talks the bench protocol through a BenchClient on the bench's own clock (realtime, as
every real bench): each period it takes whatever frames have arrived and sends each command
frame at its DBC cycle time. `LockstepLink` runs the twin on the worker's clock: it asks the
twin for lockstep (TWIN_CLOCK, with the run's period and noise seed), ends every period's
commands with MOTOR_CMD, and at the start of the next period waits for that command's answer —
the fast frames carrying its counter — so that period k always reads the bench's state after
exactly k steps, however long the host took. No answer within `ANSWER_TIMEOUT_S` of wall time
is a lost link. `in_process_bench` joins a LockstepLink to a twin on an in-process wire: the dry
run, the same frames through the same DBC scaling, as fast as the CPU allows.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

from trackbench.bench.client import BenchClient
from trackbench.bench.errors import BenchError
from trackbench.bench.port import wire
from trackbench.bench.protocol import Decoded
from trackbench.bench.truth import FIELDS as TRUTH_FIELDS
from trackbench.bench.truth import TwinTruth
from trackbench.bench.twin import TwinNode
from trackbench.bench.twin_model import Commands as BenchCommands
from trackbench.bench.twin_model import TwinModel
from trackbench.physics.brakes import PA_PER_MPA

BENCH_WAIT_S = 5.0  # how long a run waits for the bench's first frames before it gives up
ANSWER_TIMEOUT_S = 1.0  # issue 11: a lockstep twin silent for 1 s of wall time is a lost link
REALTIME_CLOCK = {"TwinClock": 0, "TwinPeriodUs": 1000, "TwinSeed": 0}  # period, seed unused


@dataclass(slots=True)
class Measurements:
    """The latest bench values, SI but for rpm, MPa and °C (named so); torques braking > 0."""

    speed_rpm_left: float = 0.0
    speed_rpm_right: float = 0.0
    brake_torque_nm_left: float = 0.0
    brake_torque_nm_right: float = 0.0
    chamber_torque_nm: float = 0.0
    line_pressure_mpa_left: float = 0.0
    line_pressure_mpa_right: float = 0.0
    retarder_torque_nm_left: float = 0.0
    retarder_torque_nm_right: float = 0.0
    motor_torque_nm_left: float = 0.0
    motor_torque_nm_right: float = 0.0
    disc_temp_c_left: float = 25.0
    disc_temp_c_right: float = 25.0
    bench_state: int = 0
    estop_pressed: bool = False  # the bench's own button
    estop_latched: bool = False  # the bench's e-stop latched, whoever pressed it
    safe_torque_off: bool = False
    fast_age_s: float = float("inf")  # since the older of the two fast frames arrived

    @property
    def motor_torque_abs_nm_left(self) -> float:
        return abs(self.motor_torque_nm_left)

    @property
    def motor_torque_abs_nm_right(self) -> float:
        return abs(self.motor_torque_nm_right)


@dataclass(slots=True)
class Commands(BenchCommands):
    """What the worker asks of the bench this period: the bench's commands (SI) and the e-stop."""

    estop: bool = False
    estop_cause: int = 0


class Link(Protocol):
    """Read the bench at the start of a period, write the commands at its end."""

    def read(self, now: float) -> Measurements: ...

    def write(self, commands: Commands, now: float) -> None: ...

    def close(self) -> None:
        """After the last period: hand the bench back (a lockstep twin to its own clock)."""
        ...

    def calibrate(self, calibration: dict[str, tuple[float, float]]) -> None:
        """Apply each field's (gain, offset) to its readings from now on."""
        ...


#: DBC signal → Measurements field, for the frames the bench sends.
_SIGNALS = {
    "SpindleSpeedLeft": "speed_rpm_left",
    "SpindleSpeedRight": "speed_rpm_right",
    "BrakeTorqueLeft": "brake_torque_nm_left",
    "BrakeTorqueRight": "brake_torque_nm_right",
    "ChamberTorque": "chamber_torque_nm",
    "LinePressureLeft": "line_pressure_mpa_left",
    "LinePressureRight": "line_pressure_mpa_right",
    "RetarderTorqueLeft": "retarder_torque_nm_left",
    "RetarderTorqueRight": "retarder_torque_nm_right",
    "MotorTorqueFbLeft": "motor_torque_nm_left",
    "MotorTorqueFbRight": "motor_torque_nm_right",
    "DiscTempLeft": "disc_temp_c_left",
    "DiscTempRight": "disc_temp_c_right",
    "BenchState": "bench_state",
    "EStopPressed": "estop_pressed",
    "FaultEStop": "estop_latched",
    "FaultWatchdog": "safe_torque_off",
}
LATCHED = (
    "the bench's e-stop is latched: reset it first, with a reason (the dashboard's bench card, or "
    "POST /api/v1/benches/{id}/estop/reset)"
)


class CanLink:
    """The bench over CAN on its own clock: the worker's frames at their DBC rates, the
    bench's taken in as they come."""

    def __init__(self, client: BenchClient, period_s: float) -> None:
        self.client = client
        self.period_s = period_s
        self.measurements = Measurements()
        protocol = client.protocol
        self._every = {
            name: max(1, round(protocol.cycle_time_s(name) / period_s))
            for name in ("MOTOR_CMD", "BRAKE_CMD", "BENCH_CMD", "HEARTBEAT_WORKER", "ESTOP_WORKER")
        }
        self._tick = 0
        self._estop_sent = False
        self._brakes_sent: tuple[float, ...] = ()
        #: per frame the bench sends, its (signal, Measurements field) pairs
        self._fields = {
            m.name: tuple((s.name, _SIGNALS[s.name]) for s in m.signals if s.name in _SIGNALS)
            for m in protocol.database.messages
        }
        self._calibrated: dict[str, tuple[tuple[str, str, float, float], ...]] = {}

    def calibrate(self, calibration: dict[str, tuple[float, float]]) -> None:
        """Readings of the fields in `calibration` ({field: (gain, offset)}) become
        gain · raw + offset as they arrive (contracts/calibration.py); the others stay raw."""
        self._calibrated = {
            name: tuple((s, f, *calibration[f]) for s, f in pairs if f in calibration)
            for name, pairs in self._fields.items()
        }
        self._fields = {
            name: tuple((s, f) for s, f in pairs if f not in calibration)
            for name, pairs in self._fields.items()
        }

    def _take(self, frame: Decoded, now: float) -> None:
        """A frame from the bench: its values into the measurements, its arrival noted."""
        self.client.take(frame, now)
        m, signals = self.measurements, frame.signals
        for signal, field in self._fields[frame.name]:
            setattr(m, field, signals[signal])
        for signal, field, gain, offset in self._calibrated.get(frame.name, ()):
            setattr(m, field, gain * signals[signal] + offset)

    def _drain(self, now: float) -> None:
        port = self.client.port
        while (frame := port.recv(0.0)) is not None:
            self._take(frame, now)

    def wait_for_bench(self, timeout_s: float = BENCH_WAIT_S) -> None:
        """Before the first period: the fast measurement frames arriving, and the bench's
        status saying its e-stop is not latched (a run never clears it). A twin left in
        lockstep by a worker that went away returns to its own clock (a real bench ignores
        TWIN_CLOCK)."""
        self.client.send("TWIN_CLOCK", REALTIME_CLOCK)
        end = time.perf_counter() + timeout_s
        wanted = ("MEAS_FAST_LEFT", "MEAS_FAST_RIGHT", "BENCH_STATUS")
        while time.perf_counter() < end:
            self._drain(time.perf_counter())
            if all(name in self.client.seen for name in wanted):
                self._refuse_latched()
                return
            time.sleep(0.001)
        raise BenchError(f"no bench on the bus: no measurement frames within {timeout_s:g} s")

    def _refuse_latched(self) -> None:
        if self.measurements.estop_latched:
            raise BenchError(LATCHED)

    def _rearm(self) -> None:
        """First frame of a run: the drives disabled: a drive leaves safe torque off only after
        it has seen enable go low (the previous run's end tripped the bench's watchdog when its
        worker went silent). In the first period, so that the commands that follow keep the
        watchdog fed. A latched e-stop is not a drive's trip: only ESTOP_RESET clears it."""
        self.client.send(
            "MOTOR_CMD", {"MotorTorqueCmdLeft": 0.0, "MotorTorqueCmdRight": 0.0, "MotorEnable": 0}
        )

    def read(self, now: float) -> Measurements:
        self._drain(now)
        client, m = self.client, self.measurements
        m.fast_age_s = max(client.age("MEAS_FAST_LEFT", now), client.age("MEAS_FAST_RIGHT", now))
        return m

    def write(self, commands: Commands, now: float) -> None:
        if self._tick == 0:
            self._rearm()
        self._send_commands(commands)
        self._tick += 1

    def _send_commands(self, c: Commands) -> int | None:
        """The period's frames, MOTOR_CMD last (in lockstep it is the step); its counter."""
        due = {name: self._tick % every == 0 for name, every in self._every.items()}
        send = self.client.send
        brakes = (*c.pressure_pa, *c.retarder_excitation)
        if due["BRAKE_CMD"] or brakes != self._brakes_sent:  # cyclic, and at once on a change
            self._brakes_sent = brakes
            send(
                "BRAKE_CMD",
                {
                    "PressureCmdLeft": c.pressure_pa[0] / PA_PER_MPA,
                    "PressureCmdRight": c.pressure_pa[1] / PA_PER_MPA,
                    "RetarderCmdLeft": 100.0 * c.retarder_excitation[0],
                    "RetarderCmdRight": 100.0 * c.retarder_excitation[1],
                },
            )
        if due["BENCH_CMD"]:
            send(
                "BENCH_CMD",
                {
                    "FlywheelCmdLeft": c.flywheels[0],
                    "FlywheelCmdRight": c.flywheels[1],
                    "BenchModeCmd": 2 if c.estop else 1,
                },
            )
        if due["HEARTBEAT_WORKER"]:
            send("HEARTBEAT_WORKER", {})
        if due["ESTOP_WORKER"] or c.estop != self._estop_sent:  # at once on a change
            send("ESTOP_WORKER", {"EStopCommand": c.estop, "EStopCause": c.estop_cause})
            self._estop_sent = c.estop
        return send(
            "MOTOR_CMD",
            {
                "MotorTorqueCmdLeft": c.motor_torque_nm[0],
                "MotorTorqueCmdRight": c.motor_torque_nm[1],
                "MotorEnable": c.motor_enable,
            },
        )

    def close(self) -> None:
        """A bench on its own clock needs nothing at the end."""


class LockstepLink(CanLink):
    """The twin on the worker's clock: each MOTOR_CMD is one step, answered before the next
    period reads (docs/bench.md, "Two clocks"; ../shared/design/lockstep.md)."""

    def __init__(
        self, client: BenchClient, period_s: float, seed: int, truth: TwinTruth | None = None
    ) -> None:
        super().__init__(client, period_s)
        self.seed, self.truth = seed, truth or TwinTruth()
        protocol = client.protocol
        self._answers = {
            name: counter[0]
            for name in protocol.lockstep_answers()
            if (counter := protocol.alive_counter(name)) is not None
        }
        self._awaiting: int | None = None  # the counter of the MOTOR_CMD not yet answered
        self._sent_at = 0.0  # its wall time
        self._answered_at = time.perf_counter()
        self._lost = False

    def wait_for_bench(self, timeout_s: float = BENCH_WAIT_S) -> None:
        """Ask for lockstep with the run's truth; the twin restarts and sends its state (answer
        0) after a status with Lockstep set. Frames from before the restart are dropped."""
        for index, name in enumerate(TRUTH_FIELDS):
            value = getattr(self.truth, name)
            self.client.send("TWIN_TRUTH", {"TruthField": index, "TruthValue": value})
        self.client.send(
            "TWIN_CLOCK",
            {
                "TwinClock": 1,
                "TwinPeriodUs": round(self.period_s * 1e6),
                "TwinSeed": self.seed,
            },
        )
        end = time.perf_counter() + timeout_s
        port = self.client.port
        while (frame := port.recv(max(end - time.perf_counter(), 0.0))) is not None:
            if frame.name == "BENCH_STATUS" and frame.signals["Lockstep"]:
                self._take(frame, 0.0)
                self._awaiting, self._sent_at = 0, time.perf_counter()
                if self._wait_answer(0.0, end):
                    self._refuse_latched()
                    return
                break
        raise BenchError(
            f"the bench did not take the lockstep clock within {timeout_s:g} s: a real bench, "
            "a twin on its own clock (trackbench twin --clock realtime) or one whose spindles "
            "still turn; run on the realtime clock"
        )

    def _wait_answer(self, now: float, end: float) -> bool:
        """Take frames until every fast frame answering `_awaiting` is in, or wall time `end`."""
        port, awaiting, answers = self.client.port, self._awaiting, self._answers
        missing = len(answers)
        while missing:
            frame = port.recv(max(end - time.perf_counter(), 0.0))
            if frame is None:
                return False
            self._take(frame, now)
            counter = answers.get(frame.name)
            if counter is not None and frame.signals[counter] == awaiting:
                missing -= 1
        self._awaiting = None
        self._answered_at = time.perf_counter()
        return True

    def read(self, now: float) -> Measurements:
        if self._awaiting is not None and not self._lost:
            self._lost = not self._wait_answer(now, self._sent_at + ANSWER_TIMEOUT_S)
        else:
            self._drain(now)
        m = self.measurements
        # answered: the state after exactly the steps commanded; else the link's silence
        m.fast_age_s = time.perf_counter() - self._answered_at if self._lost else 0.0
        return m

    def write(self, commands: Commands, now: float) -> None:
        self._awaiting = self._send_commands(commands)
        self._sent_at = time.perf_counter()
        self._tick += 1

    def close(self) -> None:
        """The twin back to its own clock at once (it would go by itself after 1 s)."""
        self.client.send("TWIN_CLOCK", REALTIME_CLOCK)


def in_process_bench(
    period_s: float, seed: int, model: TwinModel, truth: TwinTruth | None = None
) -> tuple[LockstepLink, TwinNode]:
    """A LockstepLink to a twin (stepping `model`) on an in-process wire: the dry run. The twin
    steps inside the worker's MOTOR_CMD; its answer is in the worker's inbox when it returns."""
    worker_end, bench_end = wire()
    twin = TwinNode(bench_end, model)
    bench_end.listen(twin.take)
    link = LockstepLink(BenchClient(worker_end), period_s, seed, truth)
    link.wait_for_bench()
    return link, twin
