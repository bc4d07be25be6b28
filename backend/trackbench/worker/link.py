"""The worker's view of the bench: measurements in, commands out, over CAN or in-process.

`CanLink` talks the bench protocol through a BenchClient, sending each command frame at its
DBC cycle time. `DirectLink` drives a TwinModel in the same process with no bus and no pacing:
the dry run, which predicts torques and limit hits as fast as the CPU allows.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol

from trackbench.bench.client import BenchClient
from trackbench.bench.errors import BenchError
from trackbench.bench.twin import ESTOP_PRESSURE_PA
from trackbench.bench.twin_model import Commands as BenchCommands
from trackbench.bench.twin_model import TwinModel
from trackbench.physics.brakes import PA_PER_MPA, RPM_PER_RAD_S

BENCH_WAIT_S = 5.0  # how long a run waits for the bench's first frames before it gives up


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
    estop_pressed: bool = False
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
    "FaultWatchdog": "safe_torque_off",
}


class CanLink:
    """The bench over CAN: the worker's frames at their DBC rates, the bench's taken in."""

    def __init__(self, client: BenchClient, period_s: float) -> None:
        self.client = client
        self.measurements = Measurements()
        protocol = client.protocol
        self._every = {
            name: max(1, round(protocol.cycle_time_s(name) / period_s))
            for name in ("MOTOR_CMD", "BRAKE_CMD", "BENCH_CMD", "HEARTBEAT_WORKER", "ESTOP_WORKER")
        }
        self._tick = 0
        self._estop_sent = False
        self._brakes_sent: tuple[float, ...] = ()

    def wait_for_bench(self, timeout_s: float = BENCH_WAIT_S) -> None:
        """Before the first period: both fast measurement frames must be arriving."""
        end = time.perf_counter() + timeout_s
        while time.perf_counter() < end:
            self.client.poll()
            if all(name in self.client.seen for name in ("MEAS_FAST_LEFT", "MEAS_FAST_RIGHT")):
                return
            time.sleep(0.001)
        raise BenchError(f"no bench on the bus: no measurement frames within {timeout_s:g} s")

    def _rearm(self) -> None:
        """First frames of a run: clear an e-stop latched by an earlier run or the service, and
        send the drives disabled: a drive leaves safe torque off only after it has seen enable
        go low (the previous run's end tripped the bench's watchdog when its worker went
        silent). In the first period, so that the commands that follow keep the watchdog fed."""
        self.client.send("ESTOP_WORKER", {"EStopCommand": 0, "EStopCause": 0})
        self.client.send(
            "MOTOR_CMD", {"MotorTorqueCmdLeft": 0.0, "MotorTorqueCmdRight": 0.0, "MotorEnable": 0}
        )

    def read(self, now: float) -> Measurements:
        client, m = self.client, self.measurements
        client.poll(now)
        for signal, value in client.latest.items():
            attribute = _SIGNALS.get(signal)
            if attribute is not None:
                setattr(m, attribute, value)
        m.fast_age_s = max(client.age("MEAS_FAST_LEFT", now), client.age("MEAS_FAST_RIGHT", now))
        return m

    def write(self, commands: Commands, now: float) -> None:
        if self._tick == 0:
            self._rearm()
        due = {name: self._tick % every == 0 for name, every in self._every.items()}
        c = commands
        send = self.client.send
        send(
            "MOTOR_CMD",
            {
                "MotorTorqueCmdLeft": c.motor_torque_nm[0],
                "MotorTorqueCmdRight": c.motor_torque_nm[1],
                "MotorEnable": c.motor_enable,
            },
        )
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
        self._tick += 1


class DirectLink:
    """The twin's model in this process: commands applied, one model step per period."""

    def __init__(self, model: TwinModel) -> None:
        self.model = model
        self.measurements = Measurements(fast_age_s=0.0)

    def read(self, now: float) -> Measurements:
        m, model = self.measurements, self.model
        left, right = model.sides
        m.speed_rpm_left = left.plant.measured_speed * RPM_PER_RAD_S
        m.speed_rpm_right = right.plant.measured_speed * RPM_PER_RAD_S
        m.brake_torque_nm_left = -left.plant.measured_torque
        m.brake_torque_nm_right = -right.plant.measured_torque
        m.chamber_torque_nm = model.measured_axle_nm
        m.line_pressure_mpa_left = left.lag.pressure_pa / PA_PER_MPA
        m.line_pressure_mpa_right = right.lag.pressure_pa / PA_PER_MPA
        m.retarder_torque_nm_left, m.retarder_torque_nm_right = left.retarder_nm, right.retarder_nm
        m.motor_torque_nm_left = left.plant.motor_torque
        m.motor_torque_nm_right = right.plant.motor_torque
        m.disc_temp_c_left, m.disc_temp_c_right = left.disc_c, right.disc_c
        return m

    def write(self, commands: Commands, now: float) -> None:
        c, target = commands, self.model.commands
        if c.flywheels != target.flywheels:
            self.model.engage_flywheels(list(c.flywheels))
        target.motor_torque_nm[:] = c.motor_torque_nm
        target.motor_enable = c.motor_enable and not c.estop
        target.pressure_pa[:] = [ESTOP_PRESSURE_PA] * 2 if c.estop else c.pressure_pa
        target.retarder_excitation[:] = c.retarder_excitation
        self.model.step(safe_torque_off=c.estop)
