"""Hold and resume (issue 18): the operator's pause of a running plan, as NI PAtools' pause.

A hold takes the motor torque off and applies the brakes until both spindles rest (the safe
state's teardown, without the e-stop bit and without ending the run), then keeps them braked at
rest. The spindles are never held at speed: that needs motor torque, which a hold removes. While
held the plan's time stands still: the interrupted step's timeout and the run's budget do not
run. Resume repeats the interrupted step from its start; a stop (a brake step) needs its entry
speed, so it is repeated from the spin-up that feeds it. An interrupted stop is not scored (its
samples stay in the record, and the hold's events say which they are): the stop's Table 3 row is
the repeat's, the completed one. E-stops and faults keep precedence: the loop checks them before
the hold, and its safe state ends the hold with the run.
"""

from __future__ import annotations

from enum import StrEnum

from trackbench.contracts.plans import Plan, StopWindow

# assumption: a held bench is a paused test, not a parked one; held longer (in all) the run ends
# with a controlled stop. A hold is ordered only with room on the disk for that long a record.
HOLD_MAX_S = 300.0


class HoldState(StrEnum):
    """Where a hold is: the event cause of its entry, and the progress's `held`."""

    HOLDING = "hold"  # ordered: torque off, brakes on, the spindles coming to rest
    HELD = "held"  # both spindles at rest: a resume may come
    RESUMED = "resume"  # the interrupted step starts again


def resume_index(plan: Plan, index: int) -> int:
    """The step a resume repeats: the interrupted one or, for a brake step, the first of the
    spin-ups right before its latest spin-up (a stop needs its entry speed; a brake without a
    spin-up before it repeats alone and, from rest, fails its entry)."""
    steps = plan.steps
    if steps[index].kind != "brake":
        return index
    spin_ups = [k for k in range(index) if steps[k].kind == "spin_up"]
    if not spin_ups:
        return index
    first = spin_ups[-1]
    while first > 0 and steps[first - 1].kind == "spin_up":
        first -= 1
    return first


def unscored_stops(plan: Plan, stops: list[StopWindow], index: int) -> tuple[list[StopWindow], str]:
    """`stops` without those a hold in step `index` repeats (its stop, or one the resume goes
    back over), and the clause that says which samples were theirs."""
    first = resume_index(plan, index)
    kept = [w for w in stops if not first <= w.step_index <= index]
    clause = "".join(
        f"; stop {sum(s.kind == 'brake' for s in plan.steps[: w.step_index + 1])} unscored "
        f"(samples {w.first_sample}–{w.last_sample}), repeated on resume"
        for w in stops
        if w not in kept
    )
    return kept, clause


class Hold:
    """The hold's state and its time: `held_s(t)` is every hold's length until `t`."""

    def __init__(self) -> None:
        self.state: HoldState | None = None
        self.wanted = False  # a hold ordered, taken at the next period
        self.resume_wanted = False
        self.interrupted = -1  # the step the hold interrupted
        self._since = 0.0
        self._past_s = 0.0

    @property
    def active(self) -> bool:
        return self.state in (HoldState.HOLDING, HoldState.HELD)

    def begin(self, t: float, step_index: int) -> None:
        self.state, self.interrupted, self._since = HoldState.HOLDING, step_index, t
        self.wanted = self.resume_wanted = False

    def end(self, t: float) -> float:
        """The hold resumed at `t`: how long it held."""
        self._past_s += t - self._since
        self.state, self.resume_wanted = HoldState.RESUMED, False
        return t - self._since

    def held_s(self, t: float) -> float:
        return self._past_s + (t - self._since if self.active else 0.0)
