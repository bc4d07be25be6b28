"""One side of the real-time loop body: the target forward, then the controller.

The worker calls `SideLoop.step` once per period and side with what the sensors read; the
offline runner calls the very same object.
"""

from __future__ import annotations

from trackbench.loadsim.controllers import Controller
from trackbench.loadsim.target import VehicleWheel


class SideLoop:
    """G_em driven by the measured torque, and the controller that makes the spindle follow it."""

    __slots__ = ("command", "controller", "target", "vehicle_speed")

    def __init__(self, target: VehicleWheel, controller: Controller) -> None:
        self.target = target
        self.controller = controller
        self.vehicle_speed = target.speed
        self.command = 0.0

    def step(self, measured_torque_nm: float, measured_speed_rad_s: float) -> float:
        """One period: ω_em[k] and its rate from T[k], then the motor command u[k] (N·m)."""
        target = self.target
        speed = target.speed
        accel = target.step(measured_torque_nm)
        self.vehicle_speed = speed
        self.command = self.controller.step(speed, accel, measured_speed_rad_s, measured_torque_nm)
        return self.command
