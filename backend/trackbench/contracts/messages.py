"""What a worker process tells the service that started it, in order: `Started` once the bench
has answered, a `ChunkMessage` per 40 samples (25 Hz at 1 kHz: also the worker's heartbeat),
then `Finished` with the run's summary, or `Failed` with a sentence if no loop could run. A
worker on a bench agent's PC may be out of reach for a while (`Unreachable`, issue 17): its
agent keeps the bench safe and sends everything once the link is back."""

from __future__ import annotations

from dataclasses import dataclass, field

from trackbench.contracts.channels import Chunk
from trackbench.contracts.events import Event, Outcome
from trackbench.contracts.plans import StopWindow
from trackbench.pacing import PacingReport


@dataclass(frozen=True)
class Started:
    """The bench answered; the loop's first period follows."""

    wall_s: float  # UNIX time


@dataclass(frozen=True)
class ChunkMessage:
    """Samples (rows × CHANNELS), the events since the previous chunk, and the UNIX time of the
    hand-on: within one period of the newest sample (the live latency's origin)."""

    rows: Chunk
    events: list[Event]
    wall_s: float


@dataclass
class RunSummary:
    """How a loop ended: outcome, every event, the stops' sample windows, its figures."""

    outcome: Outcome
    events: list[Event]
    stops: list[StopWindow]
    pacing: PacingReport | None = None  # None: unpaced (a dry run)
    bus_load: float | None = None  # fraction of the bus bitrate, None without a bus
    frames_per_s: float | None = None
    rejected: dict[str, int] = field(default_factory=dict)  # frames refused, by kind
    link_lag_s: float = 0.0  # how long after a command the recorded measurements show it


@dataclass(frozen=True)
class Finished:
    summary: RunSummary


@dataclass(frozen=True)
class Failed:
    """No loop ran (the bus would not open, the bench did not answer or is e-stopped)."""

    reason: str


@dataclass(frozen=True)
class Unreachable:
    """The worker's bench agent is not connected (since `since_s`, time.monotonic()): silence
    is no hang; the agent watches the worker and keeps what it sends until the link returns."""

    since_s: float


WorkerMessage = Started | ChunkMessage | Finished | Failed
