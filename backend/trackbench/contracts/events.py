"""Events of a run and their causes; the stop causes the bench protocol knows."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Literal


class EventKind(StrEnum):
    STEP = "step"  # cause: the step's kind
    ALARM = "alarm"  # cause: the limit's name
    SAFE_STATE = "safe_state"  # cause: a StopCause
    END = "end"  # cause: the StopCause the run ended with
    IDENTIFIED = "identified"  # cause: what (the shaft); value: its stiffness (N·m/rad)
    SERVICE = "service"  # recorded by the service, not the loop
    HOLD = "hold"  # cause: hold, held or resume (worker/hold.py HoldState)


class StopCause(StrEnum):
    """Why a run went to its safe state."""

    OPERATOR = "operator"  # an e-stop from the dashboard or the API, through the worker
    BENCH_ESTOP = "bench_estop"  # the bench's own button, or its latch reported
    SERVICE_LOST = "service_lost"  # the worker's parent (the service) is gone
    LINK_LOST = "link_lost"  # no bench frame for the link timeout
    LINK_FAILED = "link_failed"  # the bus itself failed
    CRITICAL_LIMIT = "critical_limit"
    SENSOR_STUCK = "sensor_stuck"
    WORKER_FAULT = "worker_fault"  # a bug in a step, a step's timeout, a failed entry
    WORKER_HUNG = "worker_hung"  # the service heard nothing from the worker for a second
    STORE_FAILED = "store_failed"  # the service could not store the run (a full disk, say)
    END = "end"  # the plan completed: a controlled stop
    ABORT = "abort"  # the operator's controlled stop


#: causes that end a run in the safe state without the e-stop bit; every other is an e-stop,
#: which overrides them when it comes during their teardown
CONTROLLED = (StopCause.END, StopCause.ABORT)
#: ESTOP_WORKER's EStopCause (the DBC's value table); any other cause is a worker fault (4)
ESTOP_CAUSES = {
    StopCause.OPERATOR: 1,
    StopCause.BENCH_ESTOP: 1,
    StopCause.SERVICE_LOST: 1,
    StopCause.LINK_LOST: 2,
    StopCause.CRITICAL_LIMIT: 3,
    StopCause.END: 5,
}
WORKER_FAULT_CODE = 4

Outcome = Literal["completed", "aborted"]


@dataclass(frozen=True)
class Event:
    """Something that happened: seconds since the run began, a kind, and what caused it."""

    t_s: float
    kind: EventKind
    cause: str  # a StopCause for safe_state and end; the step's kind; the limit's name
    detail: str = ""
    value: float | None = None  # the figure behind it: an alarm's reading, the link's silence (s)

    def as_json(self) -> dict[str, object]:
        value = self.value if self.value is None or math.isfinite(self.value) else None
        return {
            "t_s": round(self.t_s, 4),
            "kind": str(self.kind),
            "cause": str(self.cause),
            "detail": self.detail,
            "value": value,
        }
