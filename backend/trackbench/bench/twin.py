"""The bench digital twin as a CAN node: the TwinModel behind the bench protocol.

Every period it drains the commands received, steps the model and sends the measurement frames
at the DBC's cycle times. Like a real drive it has its own watchdog: when neither MOTOR_CMD nor
HEARTBEAT_WORKER has arrived for 50 ms it removes motor torque (safe torque off) and keeps it off
until the worker disables and re-enables the motors. An e-stop (its own button, or the worker's
ESTOP_WORKER frame) also applies the brakes at `estop_pressure_pa`.

Faults for tests are scheduled in seconds after the first command frame: drop or delay frames,
freeze or spike a sensor signal, stop answering, press the e-stop button.
"""

from __future__ import annotations

import collections
import gc
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import can

from trackbench.bench.errors import BenchError, ProtocolError
from trackbench.bench.protocol import Decoded, Protocol
from trackbench.bench.twin_model import TwinModel
from trackbench.pacing import Pacer, prefer_realtime
from trackbench.physics.brakes import PA_PER_MPA, RPM_PER_RAD_S

WATCHDOG_S = 0.05  # issue 4: without commands or heartbeat for 50 ms the drive removes torque
# it trips that much earlier, so that its own 1 ms period and pacing jitter keep it within 50 ms
WATCHDOG_MARGIN_S = 0.002
ESTOP_PRESSURE_PA = 3e6  # assumption: the bench's emergency brake pressure, top of the test range

GC_EVERY_TICKS = 1000  # one young-generation collection a second
TWIN_PRIORITY = 10  # SCHED_FIFO where allowed, below the hub's and the worker's
ON_CHANGE = ("BENCH_STATUS", "ESTOP_BENCH")  # cyclic, and at once when a value changes
FaultKind = Literal["drop", "delay", "freeze", "spike", "silence", "estop"]
FAULT_KINDS: tuple[FaultKind, ...] = ("drop", "delay", "freeze", "spike", "silence", "estop")
STATE = {"init": 0, "ready": 1, "running": 2, "safe_torque_off": 3, "fault": 4}


@dataclass(frozen=True)
class Fault:
    """One injected fault: from `at_s` for `duration_s` (inf: for good) after the first command.

    `target` is a frame name (drop, delay; "*" for all frames) or a DBC signal name (freeze,
    spike); `value` is the delay in seconds or the spike added to the signal.
    """

    kind: FaultKind
    at_s: float = 0.0
    duration_s: float = float("inf")
    target: str = "*"
    value: float = 0.0

    @classmethod
    def parse(cls, text: str) -> Fault:
        """From `kind=drop,target=MEAS_FAST_LEFT,at=1.0,duration=0.5` (ValueError if bad)."""
        fields_ = dict(part.split("=", 1) for part in text.split(",") if "=" in part)
        kind = fields_.pop("kind", "")
        if kind not in FAULT_KINDS:
            raise ValueError(f"fault kind: expected one of {', '.join(FAULT_KINDS)}, got {kind!r}")
        names = {"at": "at_s", "duration": "duration_s", "target": "target", "value": "value"}
        values: dict[str, object] = {}
        for key, raw in fields_.items():
            if key not in names:
                raise ValueError(f"fault key: expected one of {', '.join(names)}, got {key!r}")
            values[names[key]] = raw if key == "target" else float(raw)
        return cls(kind, **values)  # type: ignore[arg-type]

    def active(self, t_s: float) -> bool:
        return self.at_s <= t_s < self.at_s + self.duration_s


@dataclass
class NodeStats:
    """Counts the twin reports (and tests check)."""

    sent: int = 0
    received: int = 0
    rejected: collections.Counter[str] = field(default_factory=collections.Counter)
    watchdog_trips: int = 0
    estops: int = 0


class TwinNode:
    """The twin on a bus. `run_for(seconds)` or `run_until(stop)`; `step()` is one period."""

    def __init__(
        self,
        bus: can.BusABC,
        model: TwinModel | None = None,
        faults: tuple[Fault, ...] = (),
        protocol: Protocol | None = None,
    ) -> None:
        self.bus = bus
        self.model = model or TwinModel()
        self.protocol = protocol or Protocol()
        self.faults = faults
        self.stats = NodeStats()
        self.period_s = self.model.period_s
        self._every = {
            m.name: max(1, round(self.protocol.cycle_time_s(m.name) / self.period_s))
            for m in self.protocol.database.messages
            if m.senders == ["BENCH"]
        }
        self._tick = 0
        self._counters: collections.Counter[str] = collections.Counter()
        self._first_command: float | None = None
        self._last_command = 0.0
        self._sto = False
        self._estop_worker = False
        self._frozen: dict[str, float] = {}
        self._delayed: collections.deque[tuple[float, can.Message]] = collections.deque()
        self._last_sent: dict[str, dict[str, float]] = {}
        self.pacer = Pacer(self.period_s, spin_s=0.0)

    # -- receiving --------------------------------------------------------------------------
    def _receive(self, now: float) -> None:
        while (msg := self.bus.recv(0.0)) is not None:
            self.stats.received += 1
            try:
                self._apply(self.protocol.decode(msg), now)
            except ProtocolError as exc:
                self.stats.rejected[exc.kind] += 1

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

    # -- safety -------------------------------------------------------------------------------
    def _elapsed(self, now: float) -> float:
        return -1.0 if self._first_command is None else now - self._first_command

    def _fault(self, kind: FaultKind, now: float, target: str = "*") -> Fault | None:
        t = self._elapsed(now)
        for fault in self.faults:
            if fault.kind == kind and fault.target in ("*", target) and fault.active(t):
                return fault
        return None

    def _estop_active(self, now: float) -> bool:
        return self._estop_worker or self._fault("estop", now) is not None

    def _safety(self, now: float) -> None:
        silent = now - self._last_command
        starved = self._first_command is not None and silent >= WATCHDOG_S - WATCHDOG_MARGIN_S
        if starved and not self._sto:
            self.stats.watchdog_trips += 1
        if self._estop_active(now) and not self._sto:
            self.stats.estops += 1
        if starved or self._estop_active(now):
            self._sto = True
        if self._estop_active(now):
            cmd = self.model.commands
            cmd.pressure_pa = [ESTOP_PRESSURE_PA, ESTOP_PRESSURE_PA]

    # -- sending ------------------------------------------------------------------------------
    def _measurements(self, now: float) -> dict[str, dict[str, float]]:
        m = self.model
        left, right = m.sides
        cmd = m.commands
        state = (
            "safe_torque_off"
            if self._sto
            else (
                "init"
                if self._first_command is None
                else ("running" if cmd.motor_enable else "ready")
            )
        )
        return {
            "MEAS_FAST_LEFT": {
                "SpindleSpeedLeft": left.plant.measured_speed * RPM_PER_RAD_S,
                "BrakeTorqueLeft": -left.plant.measured_torque,
            },
            "MEAS_FAST_RIGHT": {
                "SpindleSpeedRight": right.plant.measured_speed * RPM_PER_RAD_S,
                "BrakeTorqueRight": -right.plant.measured_torque,
            },
            "CHAMBER": {"ChamberTorque": m.measured_axle_nm},
            "MEAS_SLOW_LEFT": {
                "LinePressureLeft": left.lag.pressure_pa / PA_PER_MPA,
                "RetarderTorqueLeft": left.retarder_nm,
                "MotorTorqueFbLeft": left.plant.motor_torque,
                "DiscTempLeft": left.disc_c,
            },
            "MEAS_SLOW_RIGHT": {
                "LinePressureRight": right.lag.pressure_pa / PA_PER_MPA,
                "RetarderTorqueRight": right.retarder_nm,
                "MotorTorqueFbRight": right.plant.motor_torque,
                "DiscTempRight": right.disc_c,
            },
            "BENCH_STATUS": {
                "BenchState": STATE[state],
                "FaultWatchdog": self._sto,
                "FaultEStop": self._estop_active(now),
                "FaultDriveLeft": 0,
                "FaultDriveRight": 0,
                "FaultSensor": 0,
                "FaultOverTemp": 0,
                "AxleCoupled": m.params.axle.mode == "rigid",
                "FlywheelsLeft": cmd.flywheels[0],
                "FlywheelsRight": cmd.flywheels[1],
            },
            "HEARTBEAT_BENCH": {},
            "ESTOP_BENCH": {"EStopPressed": self._fault("estop", now) is not None},
        }

    def _with_faults(self, values: dict[str, float], now: float) -> None:
        """Freeze or spike the signals a fault names, in place."""
        for signal in list(values):
            if self._fault("freeze", now, signal):
                values[signal] = self._frozen.setdefault(signal, values[signal])
            else:
                self._frozen.pop(signal, None)
            spike = self._fault("spike", now, signal)
            if spike:
                values[signal] += spike.value

    def _send_due(self, now: float) -> None:
        if self._fault("silence", now):
            return
        for name, values in self._measurements(now).items():
            changed = name in ON_CHANGE and values != self._last_sent.get(name)
            if self._tick % self._every[name] and not changed:
                continue
            if name in ON_CHANGE:
                self._last_sent[name] = dict(values)
            if self._fault("drop", now, name):
                continue
            self._with_faults(values, now)
            counter = self.protocol.alive_counter(name)
            if counter:
                self._counters[name] += 1
                values[counter[0]] = self._counters[name] % counter[1]
            msg = self.protocol.encode(name, values, saturate=True)
            delay = self._fault("delay", now, name)
            if delay:
                self._delayed.append((now + delay.value, msg))
            else:
                self._send(msg)
        while self._delayed and self._delayed[0][0] <= now:
            self._send(self._delayed.popleft()[1])

    def _send(self, msg: can.Message) -> None:
        try:
            self.bus.send(msg)
            self.stats.sent += 1
        except can.CanError as exc:
            raise BenchError(f"twin: the bus refused a frame: {exc}") from exc

    # -- the loop -----------------------------------------------------------------------------
    def step(self, now: float) -> None:
        """One period: receive, watchdog and e-stop, physics, send."""
        self._receive(now)
        self._safety(now)
        self.model.step(safe_torque_off=self._sto)
        self._send_due(now)
        self._tick += 1

    def run_for(self, seconds: float, stop: Callable[[], bool] = lambda: False) -> None:
        """Paced periods for `seconds` of wall time (or until `stop()`)."""
        end = time.perf_counter() + seconds
        self.run_until(lambda: stop() or time.perf_counter() >= end)

    def run_until(self, stop: Callable[[], bool]) -> None:
        """Paced periods until `stop()` is true.

        The collector is frozen and runs only its youngest generation, once a second at a
        known point: a full collection can stall a process for tens of milliseconds, longer
        than the worker's 20 ms link watchdog.
        """
        prefer_realtime(TWIN_PRIORITY)
        gc.collect()
        gc.freeze()
        gc.disable()
        self.pacer.start()
        try:
            while not stop():
                self.step(self.pacer.wait())
                if self._tick % GC_EVERY_TICKS == 0:
                    gc.collect(0)
        finally:
            gc.enable()
