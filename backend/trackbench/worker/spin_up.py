"""The plan's spin-up step: a slow PI speed loop on each spindle brings both to the step's speed;
on the run's first spin-up the hard axle's identification rides on top, and the shaft and the
drives' lag it finds are the ones the brake steps' load simulation uses
(loadsim.shaft_identification), behind the delay the link measured.
"""

from __future__ import annotations

from collections.abc import Callable

from trackbench.contracts.events import Event, EventKind
from trackbench.contracts.plans import Step
from trackbench.loadsim.axle import Axle
from trackbench.loadsim.axle_loop import SHAFT_MODEL, prepare_axle
from trackbench.loadsim.plant import Bench
from trackbench.loadsim.shaft_identification import ShaftIdentification
from trackbench.physics.brakes import RPM_PER_RAD_S
from trackbench.worker.link import Commands, Measurements
from trackbench.worker.settings import LoopSettings

SPEED_LOOP_BANDWIDTH_RAD_S = 5.0  # assumption: spin-up speed loop, slow against the motor lag


class SpeedLoop:
    """PI speed control of one spindle for spin-up: Kp = J·ω_c, Ti = 4/ω_c (a slow, safe loop)."""

    def __init__(self, inertia: float, limit: float, period_s: float) -> None:
        self.kp = inertia * SPEED_LOOP_BANDWIDTH_RAD_S
        self.ki = self.kp * SPEED_LOOP_BANDWIDTH_RAD_S / 4.0
        self.limit, self.period_s, self.integral = limit, period_s, 0.0

    def step(self, error_rad_s: float) -> float:
        wanted = self.kp * error_rad_s + self.integral
        command = min(max(wanted, -self.limit), self.limit)
        if command == wanted:  # integrate only while not limited: anti-windup
            self.integral += self.ki * error_rad_s * self.period_s
        return command


class SpinUp:
    """A run's spin-up steps, each through `step()`, into `commands`; the identification's event
    goes to `events`."""

    def __init__(
        self,
        settings: LoopSettings,
        commands: Commands,
        events: list[Event],
        link_periods: Callable[[], int],
    ) -> None:
        """`link_periods`: the link's latency in whole periods, as the loop measures it."""
        self.settings, self.commands, self.events = settings, commands, events
        self._link_periods = link_periods
        # the hard axle as the loop knows it: configured, until the first spin-up identifies it
        self.shaft: Axle = SHAFT_MODEL
        # the drives as the loop sees them: their lag as identified, once it is, and the delay
        self.bench: Bench = settings.bench
        self.delay_periods = 1
        self._identification: ShaftIdentification | None = None
        self._identified = settings.axle != "rigid"  # independent sides: no shaft to identify
        self._speed_loops: list[SpeedLoop] = []
        self._settled_since: float | None = None

    def reset(self) -> None:
        """A spin-up interrupted (a hold): the next starts afresh, an unfinished
        identification with it."""
        self._speed_loops, self._settled_since, self._identification = [], None, None

    def step(self, step: Step, m: Measurements, t: float) -> bool:
        """One period of spin-up step `step`; True when it is done: both spindles within its
        tolerance for its settle time, and the shaft identified."""
        c = self.commands
        if not self._speed_loops:
            bench, period = self.settings.bench, self.settings.period_s
            inertia = bench.inertia((True,) * len(bench.flywheels_kgm2))
            self._speed_loops = [
                SpeedLoop(inertia, bench.motor.torque_limit_nm, period) for _ in range(2)
            ]
        target = step.speed_rpm / RPM_PER_RAD_S
        speeds = (m.speed_rpm_left / RPM_PER_RAD_S, m.speed_rpm_right / RPM_PER_RAD_S)
        c.motor_enable = True
        c.pressure_pa[:], c.retarder_excitation[:] = [0.0, 0.0], [0.0, 0.0]
        c.motor_torque_nm[:] = [
            loop.step(target - w) for loop, w in zip(self._speed_loops, speeds, strict=True)
        ]
        settled = all(abs(w * RPM_PER_RAD_S - step.speed_rpm) <= step.tolerance_rpm for w in speeds)
        self._settled_since = (self._settled_since or t) if settled else None
        at_speed = self._settled_since is not None and t - self._settled_since >= step.settle_s
        if (at_speed or self._identification is not None) and self._identify_shaft(m, t):
            self._speed_loops, self._settled_since = [], None  # the next spin-up starts afresh
            return True
        return False

    def _identify_shaft(self, m: Measurements, t: float) -> bool:
        """The hard axle's stiffness and damping, and the drives' lag, from a differential
        multisine on top of the speed loops, once per run at the first spin-up's speed
        (loadsim.shaft_identification); True when done, or when there is nothing to identify.
        The fits and the filter's solve (≈ 2 ms, once) fall in a period where the brakes are off
        and the speed loops slow."""
        if self._identified:
            return True
        s, c = self.settings, self.commands
        ident = self._identification
        if ident is None:
            j = s.bench.inertia((True,) * len(s.bench.flywheels_kgm2))
            ident = self._identification = ShaftIdentification(s.period_s, 0.5 * j, SHAFT_MODEL)
        if not ident.done:
            x, cap = ident.torque(), s.bench.motor.torque_limit_nm
            left, right = c.motor_torque_nm
            left, right = min(max(left + x, -cap), cap), min(max(right - x, -cap), cap)
            c.motor_torque_nm[:] = [left, right]
            difference = (m.speed_rpm_left - m.speed_rpm_right) / RPM_PER_RAD_S
            ident.record(m.chamber_torque_nm, difference, 0.5 * (left - right))
            return False
        self.delay_periods = 1 + self._link_periods()  # the plant's own period and the link's
        fit, drive = ident.fit(self.delay_periods)
        self.shaft, self.bench = fit.axle(SHAFT_MODEL), drive.bench(s.bench)
        prepare_axle(self.bench, s.period_s, self.shaft, delay_periods=self.delay_periods)
        found = f"{fit.describe(SHAFT_MODEL)}; {drive.describe(s.bench.motor.lag_s)}"
        self.events.append(Event(t, EventKind.IDENTIFIED, "shaft", found, fit.stiffness_nm_rad))
        self._identification, self._identified = None, True
        return True
