"""The test inputs (Fig. 23 ramp and square wave, the Section 5.3 stop) and their test torques.

Each input is a small state object: `torque(t, ω)` gives the test piece's torque on the spindle
for the period starting at t (signed, N·m), evaluated at the spindle's true speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol

from trackbench.loadsim.plant import RAD_S_PER_RPM
from trackbench.physics import brakes as brk
from trackbench.physics.brakes import PA_PER_MPA
from trackbench.physics.validation import ParameterError, positive

InputName = Literal["ramp", "square", "stop"]
INPUTS: tuple[InputName, ...] = ("ramp", "square", "stop")


class TestTorque(Protocol):
    """The test piece: its torque on the spindle for the period starting at t (N·m)."""

    def torque(self, t_s: float, speed_rad_s: float) -> float: ...


@dataclass(frozen=True, slots=True)
class Ramp:
    """Fig. 23a: a braking torque ramp, −slope·(t − start), held at −peak."""

    start_s: float = 0.5  # assumption: half a second of coasting lets every loop settle first
    slope_nm_per_s: float = 500.0  # assumption: Fig. 23 survives only as a caption
    peak_nm: float = 2000.0  # assumption: within the motor's limit even with no flywheels

    def torque(self, t_s: float, speed_rad_s: float) -> float:
        """T(t) = −min(slope·max(t − start, 0), peak)."""
        return -min(self.slope_nm_per_s * max(t_s - self.start_s, 0.0), self.peak_nm)


@dataclass(frozen=True, slots=True)
class Square:
    """Fig. 23b: a torque square wave, braking first, ±amplitude from `start_s`."""

    start_s: float = 0.5  # assumption: as the ramp
    amplitude_nm: float = 1000.0  # assumption: the test piece brakes and drives (an e-drive)
    period_s: float = 1.0  # assumption

    def torque(self, t_s: float, speed_rad_s: float) -> float:
        """T(t) = −A in the first half of each period after start, +A in the second, 0 before."""
        if t_s < self.start_s:
            return 0.0
        phase = math.fmod(t_s - self.start_s, self.period_s)
        return -self.amplitude_nm if phase < 0.5 * self.period_s else self.amplitude_nm


class Stop:
    """Section 5.3: the side's brakes, blended by spindle speed (Fig. 27), at a held pressure.

    Retarder and mechanical torques from physics.brakes at the spindle; the line pressure reaches
    the caliper through its first-order lag once the mechanical brake is blended in.
    """

    __slots__ = ("_brakes", "_lag", "_period", "_pressure_pa", "start_s")

    def __init__(
        self, brakes: brk.BrakeSystem, pressure_mpa: float, period_s: float, start_s: float = 0.2
    ) -> None:
        # start_s, assumption: a fifth of a second of coasting before the brake is applied
        positive("pressure_mpa", pressure_mpa)
        positive("period_s", period_s)
        self._brakes = brakes
        self._period = period_s
        self._pressure_pa = pressure_mpa * PA_PER_MPA
        self._lag = brk.PressureLag(brakes.pressure_time_constant_s)
        self.start_s = start_s

    def torque(self, t_s: float, speed_rad_s: float) -> float:
        """−(T_retarder + T_mechanical) while turning; nothing to oppose at rest."""
        b = self._brakes
        retarder_on, mechanical_on = brk.blending(b, speed_rad_s)
        braking = t_s >= self.start_s
        pressure = self._lag.pressure_pa
        self._lag.step(self._pressure_pa if braking and mechanical_on else 0.0, self._period)
        if speed_rad_s <= 0.0 or not braking:
            return 0.0
        retarder = brk.retarder_torque(b, speed_rad_s) if retarder_on else 0.0
        return -(retarder + brk.mechanical_torque(b, pressure))


@dataclass(frozen=True, slots=True)
class InputSpec:
    """An input's start speed and length."""

    initial_speed_rad_s: float
    duration_s: float  # for the stop: the longest it may take; it ends 0.2 s after standstill


SPECS: dict[InputName, InputSpec] = {
    "ramp": InputSpec(1000.0 * RAD_S_PER_RPM, 5.0),  # assumption: as Fig. 23 from 1000 rpm
    "square": InputSpec(1000.0 * RAD_S_PER_RPM, 5.0),  # assumption: as Fig. 23 from 1000 rpm
    "stop": InputSpec(1500.0 * RAD_S_PER_RPM, 30.0),  # Section 5.3: 1500 rpm → 0
}


def make_input(
    name: InputName, brakes: brk.BrakeSystem, pressure_mpa: float, period_s: float
) -> TestTorque:
    """A fresh input (the stop's pressure lag is state)."""
    if name == "ramp":
        return Ramp()
    if name == "square":
        return Square()
    if name == "stop":
        return Stop(brakes, pressure_mpa, period_s)
    raise ParameterError("input", f"one of {', '.join(INPUTS)}", name)
