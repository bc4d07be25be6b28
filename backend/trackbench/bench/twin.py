"""The bench digital twin as a CAN node: the TwinModel behind the bench protocol.

Every period it drains the commands received, steps the model and sends the measurement frames
at the DBC's cycle times. Like a real drive it has its own watchdog: when neither MOTOR_CMD nor
HEARTBEAT_WORKER has arrived for 50 ms it removes motor torque (safe torque off) and keeps it off
until the worker disables and re-enables the motors. An e-stop (its own button, or the worker's
ESTOP_WORKER frame) also applies the brakes at `ESTOP_PRESSURE_PA`.

The frames' signals are read off the model by bench/twin_frames.py and go out through
bench/twin_send.py (their schedule, alive counters and the faults on the wire); the faults
injected for tests are bench/twin_faults.py.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from trackbench.bench.port import Port
from trackbench.bench.protocol import Decoded
from trackbench.bench.truth import FIELDS as TRUTH_FIELDS
from trackbench.bench.twin_faults import Fault, FaultKind, active_fault
from trackbench.bench.twin_frames import fast_signals, slow_signals, status_signals
from trackbench.bench.twin_model import TwinModel
from trackbench.bench.twin_send import Transmitter
from trackbench.pacing import Pacer, prefer_realtime, scheduling_for
from trackbench.physics.brakes import PA_PER_MPA, RPM_PER_RAD_S

WATCHDOG_S = 0.05  # issue 4: without commands or heartbeat for 50 ms the drive removes torque
# it trips that much earlier, so that its own 1 ms period and pacing jitter keep it within 50 ms
WATCHDOG_MARGIN_S = 0.002
# the silence is read between two periods' starts, each late by its own wake-up: the 48th period
# counts whichever side of 48 ms the two fell (a twin hosting its hub woke ≈ 10 µs later in the
# period that relayed the last command than in a silent one, and tripped a period late: 49.0 ms)
WATCHDOG_JITTER_PERIODS = 0.5
ESTOP_PRESSURE_PA = 3e6  # assumption: the bench's emergency brake pressure, top of the test range

GC_EVERY_TICKS = 1000  # one young-generation collection a second
TWIN_PRIORITY = 10  # SCHED_FIFO where allowed, below the hub's and the worker's
# issue 11: a lockstep twin whose worker sent no MOTOR_CMD for 1 s of wall time has lost it
LOCKSTEP_IDLE_S = 1.0
LOCKSTEP_POLL_S = 0.05  # a waiting lockstep twin looks at its stop flag this often
REST_RPM = 1.0  # the twin restarts only with both spindles below this (10× the speed noise)


@dataclass
class NodeStats:
    """Counts the twin reports (and tests check)."""

    sent: int = 0
    received: int = 0
    watchdog_trips: int = 0
    # the last trip: the silence it saw, and how long its own previous period took (a twin the
    # host did not run trips late by that much; on time it trips at the 48th period of silence)
    trip_silence_s: float | None = None
    trip_own_gap_s: float | None = None
    estops: int = 0
    resets: int = 0  # latched e-stops cleared by ESTOP_RESET
    refused_resets: int = 0  # ESTOP_RESET while an e-stop was still active
    restarts: int = 0  # lockstep restarts on TWIN_CLOCK


class TwinNode:
    """The twin on a port. `run_until(stop)` in its own process (or bench/twin_host.py's loop on
    its own hub); `take(frame)` is one received frame (in lockstep a MOTOR_CMD steps one
    period); `step(now)` is one realtime period."""

    def __init__(
        self,
        port: Port,
        model: TwinModel | None = None,
        faults: tuple[Fault, ...] = (),
        lockstep: bool = True,
    ) -> None:
        self.port = port
        self.protocol = port.protocol
        self.model = model or TwinModel()
        self.faults = faults
        self.stats = NodeStats()
        self.lockstep = False
        self._lockstep_allowed = lockstep
        self._own_process = False  # own_process(): its scheduling is the twin's to choose
        self._transmitter = Transmitter(self.protocol, faults, self._send)
        self._last_command_wall = 0.0
        self._truth: dict[str, float] = {}  # TWIN_TRUTH fields for the next lockstep restart
        self.estop_latched = False  # outlives clocks, restarts and runs: only ESTOP_RESET
        self.pacer = Pacer(self.model.period_s, spin_s=0.0)
        self._start_clock()

    def _start_clock(self) -> None:
        """Period count, counters and the time bases from zero (at start, on each switch)."""
        self.period_s = self.model.period_s
        self._transmitter.restart(self.period_s, self.lockstep)
        self._tick = 0
        self._first_command: float | None = None
        self._last_command = 0.0
        self._sto = self.estop_latched
        self._estop_worker = False
        self._previous_period = 0.0

    @property
    def now(self) -> float:
        """The twin's clock: periods stepped in lockstep, the wall clock in realtime (s)."""
        return self._tick * self.period_s if self.lockstep else time.perf_counter()

    # -- receiving --------------------------------------------------------------------------
    def _receive(self, now: float) -> None:
        """Realtime: every frame that has arrived (a TWIN_CLOCK into lockstep stops the drain)."""
        while not self.lockstep and (frame := self.port.recv(0.0)) is not None:
            self.take(frame, now)

    def take(self, frame: Decoded, now: float | None = None) -> None:
        """One received frame; in lockstep a MOTOR_CMD then steps one period and answers."""
        now = self.now if now is None else now
        self.stats.received += 1
        if frame.name == "TWIN_CLOCK":
            self._switch_clock(frame.signals)
            return
        if frame.name == "TWIN_TRUTH":
            self._truth[TRUTH_FIELDS[int(frame.signals["TruthField"])]] = frame.signals[
                "TruthValue"
            ]
            return
        self._apply(frame, now)
        if not self.lockstep:
            return
        if frame.name == "MOTOR_CMD":
            self._last_command_wall = time.perf_counter()
            self._period(now, echo=int(frame.signals["MotorCmdCounter"]))
        elif frame.name in ("ESTOP_WORKER", "ESTOP_RESET"):
            self._safety(now)  # the e-stop acts and is reported now, not at the next step
            self._send_changes(now)

    def _apply(self, frame: Decoded, now: float) -> None:
        s, cmd = frame.signals, self.model.commands
        if frame.name in ("MOTOR_CMD", "HEARTBEAT_WORKER"):
            if self._first_command is None:
                self._first_command = now
            self._last_command = now
        if frame.name == "MOTOR_CMD":
            cmd.motor_torque_nm = [s["MotorTorqueCmdLeft"], s["MotorTorqueCmdRight"]]
            enable = bool(s["MotorEnable"])
            if self._sto and not enable and not self._estop_active(now):
                self._sto = False  # re-armed: the worker disabled the drive after the trip
            cmd.motor_enable = enable
        elif frame.name == "BRAKE_CMD":
            cmd.pressure_pa = [
                s["PressureCmdLeft"] * PA_PER_MPA,
                s["PressureCmdRight"] * PA_PER_MPA,
            ]
            cmd.retarder_excitation = [s["RetarderCmdLeft"] / 100, s["RetarderCmdRight"] / 100]
        elif frame.name == "BENCH_CMD":
            masks = [int(s["FlywheelCmdLeft"]), int(s["FlywheelCmdRight"])]
            if masks != cmd.flywheels:
                self.model.engage_flywheels(masks)
        elif frame.name == "ESTOP_WORKER":
            self._estop_worker = bool(s["EStopCommand"])
            if self._estop_worker:
                self._latch()
        elif frame.name == "ESTOP_RESET" and s["EStopReset"]:
            self._reset(now)

    def _latch(self) -> None:
        if not self.estop_latched:
            self.estop_latched = True
            self.stats.estops += 1

    def _reset(self, now: float) -> None:
        """ESTOP_RESET: the latch clears only once nothing commands an e-stop any more."""
        if not self.estop_latched:
            return
        if self._estop_worker or self._button(now):
            self.stats.refused_resets += 1
            return
        self.estop_latched = False
        self.stats.resets += 1

    # -- the two clocks ---------------------------------------------------------------------
    def _switch_clock(self, s: dict[str, float]) -> None:
        if not self._lockstep_allowed:
            return  # a bench on its own clock, as a real one
        if not s["TwinClock"]:
            if self.lockstep:
                self._leave_lockstep(idle=False)
            return
        if max(self.model.speeds_rad_s) * RPM_PER_RAD_S >= REST_RPM:
            return  # a bench cannot be restarted while it turns; the worker sees no lockstep
        params = self.model.nominal
        bench = dataclasses.replace(params.bench, period_s=s["TwinPeriodUs"] * 1e-6)
        truth = params.truth.with_changes(self._truth)
        self._truth = {}
        restarted = dataclasses.replace(params, bench=bench, seed=int(s["TwinSeed"]), truth=truth)
        self.model = TwinModel(restarted)
        self.lockstep = True
        self._schedule()
        self.stats.restarts += 1
        self._start_clock()
        self._last_command_wall = time.perf_counter()
        self._send_due(0.0, echo=0, everything=True)  # its state: what period 0 reads

    def _schedule(self) -> None:
        """The twin's process on its clock's scheduler (pacing.py scheduling_for); an
        in-process twin (a dry run's) leaves its host process's scheduling alone."""
        if self._own_process:
            scheduling_for("lockstep" if self.lockstep else "realtime", TWIN_PRIORITY)

    def _leave_lockstep(self, idle: bool) -> None:
        """Back to the wall clock; a worker silent this long has tripped the watchdog. The
        faults' time goes on from where the lockstep run left it."""
        elapsed = self._elapsed(self.now)
        self.lockstep = False
        self._schedule()
        self._start_clock()
        now = self._last_command = time.perf_counter()
        if elapsed >= 0.0:
            self._first_command = now - elapsed
        if idle:
            self._sto = True
            self.stats.watchdog_trips += 1
        self.pacer.start()

    # -- safety -------------------------------------------------------------------------------
    def _elapsed(self, now: float) -> float:
        return -1.0 if self._first_command is None else now - self._first_command

    def _fault(self, kind: FaultKind, now: float, target: str = "*") -> Fault | None:
        return active_fault(self.faults, kind, self._elapsed(now), target)

    def _estop_active(self, now: float) -> bool:
        return self.estop_latched or self._estop_worker or self._button(now)

    def _button(self, now: float) -> bool:
        """The bench's own e-stop button (pressed by a fault only)."""
        return bool(self.faults) and self._fault("estop", now) is not None

    def _safety(self, now: float) -> None:
        silent = now - self._last_command
        limit = WATCHDOG_S - WATCHDOG_MARGIN_S - WATCHDOG_JITTER_PERIODS * self.period_s
        starved = self._first_command is not None and silent >= limit
        if self._button(now):
            self._latch()
        estop = self._estop_active(now)
        if starved and not self._sto:
            self.stats.watchdog_trips += 1
            self.stats.trip_silence_s = silent
            self.stats.trip_own_gap_s = now - self._previous_period
        if starved or estop:
            self._sto = True
        if estop:
            cmd = self.model.commands
            cmd.pressure_pa = [ESTOP_PRESSURE_PA, ESTOP_PRESSURE_PA]

    # -- sending ------------------------------------------------------------------------------
    def _state(self) -> str:
        if self._sto:
            return "safe_torque_off"
        if self._first_command is None:
            return "init"
        return "running" if self.model.commands.motor_enable else "ready"

    def _values(self, name: str, now: float) -> dict[str, float]:
        """Frame `name`'s signals as the bench reads them now (its counter not yet filled)."""
        if name in ("MEAS_FAST_LEFT", "MEAS_FAST_RIGHT"):
            return fast_signals(self.model, name == "MEAS_FAST_RIGHT")
        if name in ("MEAS_SLOW_LEFT", "MEAS_SLOW_RIGHT"):
            return slow_signals(self.model, name == "MEAS_SLOW_RIGHT")
        if name == "CHAMBER":
            return {"ChamberTorque": self.model.measured_axle_nm}
        if name == "BENCH_STATUS":
            state, estop = self._state(), self._estop_active(now)
            return status_signals(self.model, state, self._sto, estop, self.lockstep)
        if name == "ESTOP_BENCH":
            return {"EStopPressed": self._button(now)}
        return {}  # HEARTBEAT_BENCH: its alive counter only

    def _key(self, name: str, now: float) -> tuple[object, ...]:
        """What an ON_CHANGE frame's values depend on: it goes out at once when this changes."""
        if name == "ESTOP_BENCH":
            return (self._button(now),)
        cmd = self.model.commands
        return (self._state(), self._estop_active(now), self.lockstep, *cmd.flywheels)

    def _send_due(self, now: float, echo: int | None = None, everything: bool = False) -> None:
        """The frames due this period, and an ON_CHANGE frame whose values changed; in
        lockstep (`echo`: the command's counter) the fast frames answer it; `everything`:
        every frame at once (a restarted bench's state)."""
        if self.faults and self._fault("silence", now):
            return
        out, t = self._transmitter, self._elapsed(now)
        due = out.due(self._tick, everything)
        due = (*out.changed(lambda name: self._key(name, now), due), *due)
        for name in due:
            out.emit(name, self._values(name, now), now, t, echo)
        out.release(now)

    def _send_changes(self, now: float) -> None:
        """The ON_CHANGE frames that changed, out of the schedule (a lockstep e-stop)."""
        out, t = self._transmitter, self._elapsed(now)
        for name in out.changed(lambda name: self._key(name, now)):
            out.emit(name, self._values(name, now), now, t, None)

    def _send(self, name: str, values: dict[str, float]) -> None:
        self.port.send(name, values, saturate=True)
        self.stats.sent += 1

    # -- the loop -----------------------------------------------------------------------------
    def _period(self, now: float, echo: int | None = None) -> None:
        """Watchdog and e-stop, physics, the frames due; then the next period."""
        self._safety(now)
        self._previous_period = now
        self.model.step(safe_torque_off=self._sto)
        self._send_due(now, echo)
        self._tick += 1
        if self._tick % GC_EVERY_TICKS == 0 and not gc.isenabled():
            gc.collect(0)

    def step(self, now: float) -> None:
        """One realtime period: receive, then watchdog, e-stop, physics, send."""
        self._receive(now)
        if not self.lockstep:
            self._period(now)

    def check_idle(self) -> None:
        """A lockstep twin without a MOTOR_CMD for LOCKSTEP_IDLE_S of wall time has lost its
        worker: back to its own clock, its drives off."""
        if self.lockstep and time.perf_counter() - self._last_command_wall > LOCKSTEP_IDLE_S:
            self._leave_lockstep(idle=True)

    @contextlib.contextmanager
    def own_process(self) -> Iterator[None]:
        """This process is the twin's: its scheduling follows the clock, and the collector is
        frozen and runs only its youngest generation, once a second of periods at a known
        point: a full collection can stall a process for tens of milliseconds, longer than the
        worker's 20 ms link watchdog."""
        self._own_process = True
        prefer_realtime(TWIN_PRIORITY)
        gc.collect()
        gc.freeze()
        gc.disable()
        self.pacer.start()
        try:
            yield
        finally:
            gc.enable()

    def run_until(self, stop: Callable[[], bool]) -> None:
        """Periods until `stop()` is true, on a port that waits for frames: paced on the wall
        clock, or one per MOTOR_CMD (a twin hosting its hub: bench/twin_host.py)."""
        with self.own_process():
            while not stop():
                if not self.lockstep:
                    self.step(self.pacer.wait())
                elif (frame := self.port.recv(LOCKSTEP_POLL_S)) is not None:
                    self.take(frame)
                else:
                    self.check_idle()
