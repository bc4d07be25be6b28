"""A run in progress as the service holds it: its worker, local or on a bench agent's PC, and
what its follower has taken of it so far (service/follower.py)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from trackbench.contracts.events import Event
from trackbench.contracts.messages import Unreachable, WorkerMessage
from trackbench.contracts.plans import Plan
from trackbench.service.progress import remaining_s
from trackbench.worker.hold import HoldState
from trackbench.worker.run import SAFE_STOP_WAIT_S
from trackbench.worker.settings import LoopSettings


class Worker(Protocol):
    """A run's worker as its follower and the run manager see it: a local process
    (worker/run.py BenchRun) or one on a bench agent's PC (service/agents.py RemoteRun)."""

    hung_s: float

    def next(self, timeout_s: float = 1.0) -> WorkerMessage | Unreachable | None: ...
    def stop_safely(self, timeout_s: float = SAFE_STOP_WAIT_S) -> list[WorkerMessage]: ...
    def estop(self) -> None: ...
    def abort(self) -> None: ...
    def hold(self) -> None: ...
    def resume(self) -> None: ...
    def order(self, order: str) -> None: ...


@dataclass
class Active:
    """A run in progress, as its follower knows it."""

    run_id: int
    bench_id: int | None
    worker: Worker
    plan: Plan
    settings: LoopSettings
    estimates: list[float]
    operator: str = ""
    step_index: int = -1
    step_started_s: float = 0.0
    t_s: float = 0.0
    samples: int = 0
    pending: list[np.ndarray] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    unstored: list[Event] = field(default_factory=list)
    seq: int = 0
    stop_rows: list[np.ndarray] | None = None  # the current brake step's samples, in chunks
    live_e: dict[str, float | None] = field(default_factory=dict)
    live_e_at: float = 0.0
    live_e_pending: bool = False
    hold: str | None = None  # the loop's HoldState while held: "hold", then "held"
    hold_since_s: float = 0.0
    held_s: float = 0.0  # the ended holds' length in all

    def hold_ordered(self) -> None:
        """A hold is on its way to the loop: held from now, until its event says when."""
        self.hold, self.hold_since_s = HoldState.HOLDING, self.t_s

    def took_hold_event(self, event: Event) -> None:
        """Follow the loop's hold (worker/hold.py) from its events."""
        if event.cause == HoldState.RESUMED:
            self.held_s += event.t_s - self.hold_since_s
            self.hold = None
            return
        if event.cause == HoldState.HOLDING:
            self.hold_since_s = event.t_s
        self.hold = str(event.cause)

    def progress(self) -> dict[str, Any]:
        """Step n of N, the test time (the holds left out: it stands while held), the time
        left, and the hold's state."""
        n = len(self.plan.steps)
        index = min(self.step_index, n - 1)
        elapsed_in_step = self.t_s - self.step_started_s
        holding_s = self.t_s - self.hold_since_s if self.hold else 0.0
        return {
            "step": index + 1,
            "steps": n,
            "step_kind": self.plan.steps[index].kind if index >= 0 else None,
            "elapsed_s": round(self.t_s - self.held_s - holding_s, 3),
            "remaining_s": round(remaining_s(self.estimates, index, elapsed_in_step), 1),
            "held": self.hold,
        }
