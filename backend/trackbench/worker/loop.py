"""The real-time loop body: read the bench, run the plan's step, check safety, command, record.

One `BenchLoop.period(now)` per control period. The plan's steps run in order (plan.py); during
a brake step the load simulation (loadsim) drives the motors and the brakes blend by the
emulated wheel's speed. Safety overrides everything: the bench link silent for 20 ms, a critical
limit, a stuck sensor, the bench's e-stop or the operator's, an exception in a step, a failing
bus — all lead to the one safe-state teardown (motor torque off, the brakes applied until both
spindles stand still), which also ends every normal run. Every event is kept with its time and
cause. The operator's hold (worker/hold.py) pauses the plan in between: the brakes on, the
spindles to rest, the interrupted step repeated on resume.

The spin-up step, with the shaft's identification, is worker/spin_up.py; a period's recorded row
worker/sample_row.py.
"""

from __future__ import annotations

import time

from trackbench.bench.errors import BenchError
from trackbench.contracts.events import (
    CONTROLLED,
    ESTOP_CAUSES,
    WORKER_FAULT_CODE,
    Event,
    EventKind,
    Outcome,
    StopCause,
)
from trackbench.contracts.plans import STANDSTILL_RPM, Plan, Step, StopWindow
from trackbench.loadsim.axle import Axle
from trackbench.loadsim.axle_loop import prepare_axle
from trackbench.loadsim.pairs import Pair, make_pair
from trackbench.pacing import BIN_US, Histogram
from trackbench.physics import brakes as brk
from trackbench.physics.brakes import PA_PER_MPA, RPM_PER_RAD_S
from trackbench.worker.hold import HOLD_MAX_S, Hold, HoldState, resume_index, unscored_stops
from trackbench.worker.link import Commands, Link, Measurements
from trackbench.worker.recorder import Recorder
from trackbench.worker.safety import (
    CRITICAL,
    AlarmMonitor,
    StuckSensor,
    default_limits,
    link_trip_age_s,
)
from trackbench.worker.sample_row import sample_row
from trackbench.worker.settings import LoopSettings
from trackbench.worker.spin_up import SpinUp

SAFE_PRESSURE_MPA = 2.0  # assumption: brakes the spindles to rest in seconds without locking
SAFE_REST_S = 0.5  # both spindles below STANDSTILL_RPM this long: the safe state is reached
SAFE_STATE_MAX_S = 30.0  # assumption: 2 MPa stops 3000 rpm in < 15 s; beyond, rest is unconfirmed


class BenchLoop:
    """Runs `plan` over `link`; `period(now)` is the loop body; worker/execute.py paces it."""

    def __init__(self, plan: Plan, link: Link, recorder: Recorder, settings: LoopSettings) -> None:
        self.plan, self.link, self.recorder, self.settings = plan, link, recorder, settings
        if settings.axle == "rigid":  # the shaft filter's Riccati solve: not in a period
            prepare_axle(settings.bench, settings.period_s)
        self.commands = Commands()
        self.alarms = AlarmMonitor(settings.limits or default_limits(settings.bench))
        self._link_trip_s = link_trip_age_s(settings.period_s, settings.link_timeout_s)
        # (sensor, Measurements field, live while turning (speed) or while braking (torque))
        self._stuck = [
            (StuckSensor(name), name, name.startswith("speed"))
            for name in (
                "speed_rpm_left",
                "speed_rpm_right",
                "brake_torque_nm_left",
                "brake_torque_nm_right",
            )
        ]
        self._stuck_names: set[str] = set()
        self.events: list[Event] = []
        self._spin_up = SpinUp(settings, self.commands, self.events, self._link_periods)
        self._steps = {"spin_up": self._spin_up.step, "brake": self._brake, "wait": self._wait}
        self.stops: list[StopWindow] = []
        self.frame_age = Histogram()  # the fast frames' age when read: the link's latency
        self.step_index = -1
        self.outcome: Outcome | None = None
        self.done = False
        self._safe_since: float | None = None
        self._safe_cause: StopCause | None = None
        self._rest_since: float | None = None
        self._step_started = 0.0
        self._pair: Pair | None = None
        self._operator_stop: tuple[StopCause, str] | None = None
        self._hold = Hold()
        self._t0: float | None = None
        self._t = 0.0

    @property
    def link_lag_s(self) -> float:
        """How long after a command the recorded measurements show it: the bench applies it in
        its next tick and senses with it, one period, and the worker reads the frames that
        carry it their median age later (0 in lockstep, where period k reads the answer to
        command k − 1; 0 to a period on the bench's own clock). Measured, not fitted."""
        # the median's bin by its lower edge: exactly 0 in lockstep
        age_us = max(self.frame_age.percentile_us(0.5) - BIN_US, 0.0)
        return self.settings.period_s + age_us * 1e-6

    def _link_periods(self) -> int:
        """The link's latency beyond the bench's own period, in whole periods (1 in lockstep)."""
        return round(self.link_lag_s / self.settings.period_s)

    @property
    def held_s(self) -> float:
        """How long the run has been held in all: the plan's time stands still meanwhile."""
        return self._hold.held_s(self._t)

    @property
    def shaft(self) -> Axle:
        """The hard axle as the loop knows it: configured, or as the first spin-up found it."""
        return self._spin_up.shaft

    # -- control from outside (the API, signals) ----------------------------------------------
    def estop(
        self, cause: StopCause = StopCause.OPERATOR, detail: str = "e-stop from the operator"
    ) -> None:
        """An e-stop from outside the bench: honoured at the next period, whatever the loop is
        doing, and over an abort ordered before it. `service_lost` is the worker's parent (the
        API) gone."""
        if self._operator_stop is None or self._operator_stop[0] in CONTROLLED:
            self._operator_stop = (cause, detail)

    def abort(self, detail: str = "aborted by the operator") -> None:
        """A controlled stop: the same teardown as an e-stop, without the e-stop bit; it never
        replaces an e-stop."""
        self._operator_stop = self._operator_stop or (StopCause.ABORT, detail)

    def hold(self) -> None:
        """The operator's hold, taken at the next period; nothing in a hold or the safe state."""
        self._hold.wanted = not self._hold.active

    def resume(self) -> None:
        """Repeat the held step from its start once the spindles rest; nothing unless held."""
        self._hold.resume_wanted = self._hold.active

    # -- the loop body --------------------------------------------------------------------------
    def period(self, now: float) -> None:
        """One control period at time `now` (seconds, any monotonic origin)."""
        if self._t0 is None:
            self._t0 = now
            self._enter_step(0, 0.0)
        t = self._t = now - self._t0
        started = time.perf_counter()
        try:
            m = self.link.read(now)
        except BenchError as exc:  # the bus itself failed: nothing more can be commanded
            self._link_failed(t, exc)
            return
        self._check_safety(m, t)
        self.frame_age.add(m.fast_age_s)
        if self._safe_since is None:
            try:
                if not self._held(m, t):
                    self._run_step(m, t)
            except Exception as exc:  # a bug in a step must still end in the safe state
                self._go_safe(t, StopCause.WORKER_FAULT, f"{type(exc).__name__}: {exc}")
        if self._safe_since is not None:
            self._safe_state(m, t)
        try:
            self.link.write(self.commands, now)
        except BenchError as exc:
            self._link_failed(t, exc)
            return
        self._record(m, t, (time.perf_counter() - started) * 1e6)

    def _link_failed(self, t: float, exc: BenchError) -> None:
        """The bus is gone: record it; the bench's own watchdog removes torque within 50 ms."""
        self._go_safe(t, StopCause.LINK_FAILED, str(exc))
        self._end(t, "the bus failed; the bench's watchdog removes motor torque")

    # -- safety -----------------------------------------------------------------------------
    def _check_safety(self, m: Measurements, t: float) -> None:
        for change in self.alarms.check(t, m):
            self.events.append(
                Event(t, EventKind.ALARM, change.limit.name, change.describe(), change.value)
            )
            if change.level == CRITICAL:
                self._go_safe(t, StopCause.CRITICAL_LIMIT, change.describe())
        if m.fast_age_s > self._link_trip_s and t > self.settings.link_timeout_s:
            age = m.fast_age_s
            self._go_safe(
                t, StopCause.LINK_LOST, f"no bench measurement for {age * 1e3:.0f} ms", age
            )
        # a stuck sensor is one whose fresh frames keep the same value; stale frames are the link
        fresh = m.fast_age_s <= 2 * self.settings.period_s
        turning = fresh and max(m.speed_rpm_left, m.speed_rpm_right) > 10 * STANDSTILL_RPM
        braking = turning and max(self.commands.pressure_pa) > 0.0
        for sensor, name, is_speed in self._stuck:
            if sensor.check(t, getattr(m, name), turning if is_speed else braking):
                self._stuck_names.add(name)
                self._go_safe(t, StopCause.SENSOR_STUCK, f"{name} has not changed for 50 ms")
        if self._operator_stop is not None:  # before the bench reports the latch it causes
            self._go_safe(t, *self._operator_stop)
        if m.estop_pressed:
            self._go_safe(t, StopCause.BENCH_ESTOP, "the bench's e-stop button")
        elif m.estop_latched:
            self._go_safe(t, StopCause.BENCH_ESTOP, "the bench reports its e-stop latched")

    def _go_safe(self, t: float, cause: StopCause, detail: str, value: float | None = None) -> None:
        """Into the safe state for `cause`; an e-stop cause also overrides a controlled
        teardown (abort, the plan's end) already under way, and is recorded."""
        if self._safe_since is not None:
            if self._safe_cause in CONTROLLED and cause not in CONTROLLED:
                self._safe_cause = cause
                self.events.append(Event(t, EventKind.SAFE_STATE, cause, detail, value))
                self.outcome = "aborted"
            return
        self._safe_since, self._safe_cause = t, cause
        self.events.append(Event(t, EventKind.SAFE_STATE, cause, detail, value))
        self.outcome = "completed" if cause == StopCause.END else "aborted"
        self._close_stop()

    def _brakes_on(self) -> None:
        """No motor torque, the retarders off, the brakes at the safe state's pressure."""
        c = self.commands
        c.motor_enable, c.motor_torque_nm[:] = False, [0.0, 0.0]
        c.pressure_pa[:] = [SAFE_PRESSURE_MPA * PA_PER_MPA] * 2
        c.retarder_excitation[:] = [0.0, 0.0]

    def _resting(self, m: Measurements, t: float) -> bool:
        """Both spindles below STANDSTILL_RPM for SAFE_REST_S; a stuck speed sensor cannot tell
        rest: the other one is trusted (the safe state has its time bound besides)."""
        speeds = [
            getattr(m, name)
            for name in ("speed_rpm_left", "speed_rpm_right")
            if name not in self._stuck_names
        ]
        at_rest = bool(speeds) and max(speeds) < STANDSTILL_RPM
        self._rest_since = (self._rest_since or t) if at_rest else None
        return self._rest_since is not None and t - self._rest_since >= SAFE_REST_S

    def _safe_state(self, m: Measurements, t: float) -> None:
        """The one teardown: no motor torque, brakes on until both spindles rest, then done."""
        self._brakes_on()
        c = self.commands
        c.estop = self._safe_cause not in CONTROLLED
        assert self._safe_cause is not None and self._safe_since is not None
        c.estop_cause = ESTOP_CAUSES.get(self._safe_cause, WORKER_FAULT_CODE)
        if self._resting(m, t):
            self._end(t, "spindles at rest, motor torque off")
        elif self._safe_cause == StopCause.LINK_LOST and m.fast_age_s > 1.0:
            self._end(t, "bench silent for 1 s: torque off by its watchdog")
        elif t - self._safe_since >= SAFE_STATE_MAX_S:
            self._end(t, f"rest not confirmed after {SAFE_STATE_MAX_S:g} s (brakes held)")

    def _end(self, t: float, detail: str) -> None:
        if not self.done:
            cause = self._safe_cause or StopCause.WORKER_FAULT
            self.events.append(Event(t, EventKind.END, cause, detail))
        self.done = True

    # -- the operator's hold (worker/hold.py) ---------------------------------------------------
    def _held(self, m: Measurements, t: float) -> bool:
        """The hold's period: True while it holds the bench (the step does not run). Held at
        rest, a resume with fresh measurements starts the step the hold repeats."""
        hold = self._hold
        if hold.wanted:
            self._begin_hold(t)
        if not hold.active:
            return False
        if hold.held_s(t) > HOLD_MAX_S:
            self._go_safe(t, StopCause.ABORT, f"held for over {HOLD_MAX_S:g} s in all: run ended")
            return True
        self._brakes_on()
        if hold.state == HoldState.HOLDING and self._resting(m, t):
            hold.state = HoldState.HELD
            self.events.append(
                Event(t, EventKind.HOLD, HoldState.HELD, "spindles at rest; the plan's time stands")
            )
        fresh = m.fast_age_s <= 2 * self.settings.period_s
        if hold.state == HoldState.HELD and hold.resume_wanted and fresh:
            length = hold.end(t)
            again = resume_index(self.plan, hold.interrupted)
            detail = f"after {length:.1f} s held: step {again + 1} again from its start"
            self.events.append(Event(t, EventKind.HOLD, HoldState.RESUMED, detail))
            self._enter_step(again, t)
        return True

    def _begin_hold(self, t: float) -> None:
        """Into the hold: the step's controllers reset; the stops it repeats are not scored."""
        index = self.step_index
        self._hold.begin(t, index)
        self._close_stop()
        self.stops, unscored = unscored_stops(self.plan, self.stops, index)
        self._spin_up.reset()
        self._pair, self._rest_since = None, None
        detail = f"held by the operator in step {index + 1} ({self.plan.steps[index].describe()})"
        self.events.append(Event(t, EventKind.HOLD, HoldState.HOLDING, detail + unscored))

    # -- plan steps -------------------------------------------------------------------------
    def _enter_step(self, index: int, t: float) -> None:
        self.step_index = index
        if index >= len(self.plan.steps):
            self._go_safe(t, StopCause.END, "plan complete")
            return
        step = self.plan.steps[index]
        self._step_started, self._pair = t, None
        self.events.append(
            Event(
                t,
                EventKind.STEP,
                step.kind,
                f"step {index + 1} of {len(self.plan.steps)}: {step.describe()}",
            )
        )

    def _run_step(self, m: Measurements, t: float) -> None:
        step = self.plan.steps[self.step_index]
        if t - self._step_started > step.timeout_s:
            self._go_safe(
                t,
                StopCause.WORKER_FAULT,
                f"{step.describe()}: timed out after {step.timeout_s:g} s",
            )
            return
        finished = self._steps[step.kind](step, m, t)
        if finished:
            self._enter_step(self.step_index + 1, t)

    def _brake(self, step: Step, m: Measurements, t: float) -> bool:
        s, c = self.settings, self.commands
        speeds = (m.speed_rpm_left / RPM_PER_RAD_S, m.speed_rpm_right / RPM_PER_RAD_S)
        if self._pair is None:
            initial = 0.5 * (speeds[0] + speeds[1])
            if initial * RPM_PER_RAD_S <= max(step.until_rpm, STANDSTILL_RPM):
                self._go_safe(
                    t,
                    StopCause.WORKER_FAULT,
                    f"{step.describe()}: entry needs the spindles "
                    f"above {step.until_rpm:g} rpm, they turn at "
                    f"{initial * RPM_PER_RAD_S:.0f} rpm",
                )
                return False
            self._pair = make_pair(
                s.axle,
                s.vehicle,
                step.road,
                self._spin_up.bench,  # its drives' lag as the first spin-up found it
                s.variant,
                initial,
                s.period_s,
                shaft=self._spin_up.shaft,
                delay_periods=self._spin_up.delay_periods,
            )
            self.stops.append(
                StopWindow(
                    self.step_index,
                    step,
                    self.recorder.samples,
                    initial_speed_rpm=initial * RPM_PER_RAD_S,
                )
            )
        pair = self._pair
        u = pair.step(
            -m.brake_torque_nm_left,
            -m.brake_torque_nm_right,
            speeds[0],
            speeds[1],
            m.chamber_torque_nm,
        )
        c.motor_enable, c.motor_torque_nm[:] = True, list(u)
        targets = (pair.target_speed_left, pair.target_speed_right)
        # the brakes blend by the emulated wheel's speed, as the vehicle's brake controller would
        for i, w in enumerate(targets):
            retarder_on, mechanical_on = brk.blending(s.brakes, w)
            c.pressure_pa[i] = step.pressure_mpa * PA_PER_MPA if mechanical_on else 0.0
            c.retarder_excitation[i] = 1.0 if retarder_on else 0.0
        floor = max(step.until_rpm, STANDSTILL_RPM)
        below = all(w * RPM_PER_RAD_S <= floor for w in (*speeds, *targets))
        if below:
            self._close_stop()
        return below

    def _wait(self, step: Step, m: Measurements, t: float) -> bool:
        c = self.commands
        c.motor_enable, c.motor_torque_nm[:] = False, [0.0, 0.0]
        c.pressure_pa[:] = [step.hold_pressure_mpa * PA_PER_MPA] * 2
        c.retarder_excitation[:] = [0.0, 0.0]
        return t - self._step_started >= step.duration_s

    def _close_stop(self) -> None:
        if self.stops and self.stops[-1].last_sample < 0:
            self.stops[-1].last_sample = self.recorder.samples

    # -- recording ----------------------------------------------------------------------------
    def _record(self, m: Measurements, t: float, loop_us: float) -> None:
        pair = self._pair if self._safe_since is None else None
        self.recorder.record(sample_row(t, self.step_index, m, self.commands, pair, loop_us))
