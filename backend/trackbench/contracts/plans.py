"""Plans and their steps as the worker runs them and the service stores them (parsing and
checking them is worker/plan.py's), and where a stop's samples are in a run's record."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from trackbench.physics.parameters import Road

StepKind = Literal["spin_up", "brake", "wait"]
STEP_KINDS: tuple[StepKind, ...] = ("spin_up", "brake", "wait")


class PlanError(ValueError):
    """A plan that cannot run: `field` is the dotted path of the offending key."""

    def __init__(self, field: str, reason: str) -> None:
        self.field, self.reason = field, reason
        super().__init__(f"{field}: {reason}")


@dataclass(frozen=True)
class Step:
    """One step; the fields that do not apply to its kind keep their defaults."""

    kind: StepKind
    speed_rpm: float = 1500.0  # spin_up: Section 5.3's initial spindle speed
    tolerance_rpm: float = 5.0  # spin_up: assumption, 0.3 % of 1500 rpm
    settle_s: float = 0.5  # spin_up: assumption, several speed-loop time constants
    pressure_mpa: float = 1.0  # brake
    until_rpm: float = 0.0  # brake: 0 is standstill (below STANDSTILL_RPM)
    road: Road = field(default_factory=Road)  # brake
    duration_s: float = 1.0  # wait
    hold_pressure_mpa: float = 1.0  # wait: assumption, holds the spindles at rest
    timeout_s: float = 60.0

    def describe(self) -> str:
        if self.kind == "spin_up":
            return f"spin up to {self.speed_rpm:g} rpm"
        if self.kind == "brake":
            return (
                f"brake at {self.pressure_mpa:g} MPa to {self.until_rpm:g} rpm on {self.road.kind}"
            )
        return f"wait {self.duration_s:g} s"


STANDSTILL_RPM = 1.0  # a spindle below this is at rest (10× the speed sensor's noise)


@dataclass(frozen=True)
class Plan:
    """A named list of steps."""

    name: str
    steps: tuple[Step, ...]

    @property
    def stops(self) -> tuple[Step, ...]:
        """The brake steps: each is one stop of the report."""
        return tuple(s for s in self.steps if s.kind == "brake")


@dataclass
class StopWindow:
    """Where a brake step's samples are in the record, for the report."""

    step_index: int
    step: Step
    first_sample: int
    last_sample: int = -1
    initial_speed_rpm: float = 0.0
