"""What the twin's measurement and status frames say: their signals, read off the model.

The signals are in the DBC's units (rpm, MPa, N·m, °C). The node (bench/twin.py) adds its own
state (watchdog, e-stop, clock) to BENCH_STATUS; bench/twin_send.py adds the alive counters and
the faults as the frames go out.
"""

from __future__ import annotations

from trackbench.bench.twin_model import TwinModel
from trackbench.physics.brakes import PA_PER_MPA, RPM_PER_RAD_S

STATE = {"init": 0, "ready": 1, "running": 2, "safe_torque_off": 3, "fault": 4}


def fast_signals(model: TwinModel, side: bool) -> dict[str, float]:
    """MEAS_FAST_LEFT or MEAS_FAST_RIGHT: the spindle's speed and brake torque as sensed."""
    spindle, suffix = model.sides[side], ("Left", "Right")[side]
    return {
        "SpindleSpeed" + suffix: spindle.plant.measured_speed * RPM_PER_RAD_S,
        "BrakeTorque" + suffix: -spindle.measured_torque,
    }


def slow_signals(model: TwinModel, side: bool) -> dict[str, float]:
    """MEAS_SLOW_LEFT or MEAS_SLOW_RIGHT: line pressure, retarder, motor torque, disc."""
    s, suffix = model.sides[side], ("Left", "Right")[side]
    return {
        "LinePressure" + suffix: s.actuators.pressure_pa / PA_PER_MPA,
        "RetarderTorque" + suffix: s.retarder_nm,
        "MotorTorqueFb" + suffix: s.plant.motor_torque,
        "DiscTemp" + suffix: s.disc_c,
    }


def status_signals(
    model: TwinModel, state: str, sto: bool, estop: bool, lockstep: bool
) -> dict[str, float]:
    """BENCH_STATUS: the node's `state` (a STATE key), its safe torque off and e-stop, its
    clock, and the bench's axle and flywheels."""
    cmd = model.commands
    return {
        "BenchState": STATE[state],
        "FaultWatchdog": sto,
        "FaultEStop": estop,
        "FaultDriveLeft": 0,
        "FaultDriveRight": 0,
        "FaultSensor": 0,
        "FaultOverTemp": 0,
        "AxleCoupled": model.params.axle.mode == "rigid",
        "Lockstep": lockstep,
        "FlywheelsLeft": cmd.flywheels[0],
        "FlywheelsRight": cmd.flywheels[1],
    }
