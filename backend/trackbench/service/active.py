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

    def progress(self) -> dict[str, Any]:
        n = len(self.plan.steps)
        index = min(self.step_index, n - 1)
        elapsed_in_step = self.t_s - self.step_started_s
        return {
            "step": index + 1,
            "steps": n,
            "step_kind": self.plan.steps[index].kind if index >= 0 else None,
            "elapsed_s": round(self.t_s, 3),
            "remaining_s": round(remaining_s(self.estimates, index, elapsed_in_step), 1),
        }
