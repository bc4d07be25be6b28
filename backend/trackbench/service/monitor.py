"""The bench's status while no run holds it, its latched e-stop, and the service's e-stop line.

Between runs a thread opens the bus once a second for a short look (`PROBE_S`): a bench that
sends is connected; BENCH_STATUS gives its state and faults, HEARTBEAT_BENCH its liveness. During
a run the worker owns the loop and the run manager reports for it (`from_run`). Decoding the
whole bus all the time would cost the loop CPU on a 2-core machine; a 10 % duty look does not.

The e-stop (`press`) goes out on the bench's EStopLine at once, so it reaches the bench even when
no worker runs or the worker is hung. The bench latches it, and so does the monitor: a bench
whose e-stop was pressed here, whose run ended in an e-stop, or that reports FaultEStop is
latched until an operator's `reset` is confirmed by the bench's own status. No run launches on
a latched bench.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any, Protocol

from trackbench.bench.bus import BusConfig, open_bus
from trackbench.bench.client import BenchClient
from trackbench.bench.errors import BenchError
from trackbench.bench.port import CanPort
from trackbench.service.estop import EStopLine

PROBE_S = 0.1  # long enough for 10 BENCH_STATUS frames (10 ms cycle) and a heartbeat
PROBE_EVERY_S = 1.0
STATES = ("init", "ready", "running", "safe_torque_off", "fault")  # the DBC's BenchState table
FAULTS = (
    "FaultWatchdog",
    "FaultEStop",
    "FaultDriveLeft",
    "FaultDriveRight",
    "FaultSensor",
    "FaultOverTemp",
)
RESET_CONFIRM_S = 0.2  # long enough for BENCH_STATUS (10 ms cycle) after the reset


@dataclass
class BenchStatus:
    connected: bool = False
    state: str = "unknown"
    faults: list[str] = field(default_factory=list)
    last_seen: float | None = None  # time.time() of the last frame from the bench
    current_run_id: int | None = None
    detail: str = ""

    def as_json(self) -> dict[str, Any]:
        age = None if self.last_seen is None else max(time.time() - self.last_seen, 0.0)
        return {
            "connected": self.connected,
            "state": self.state,
            "faults": self.faults,
            "heartbeat_age_s": age,
            "current_run_id": self.current_run_id,
            "detail": self.detail,
        }


def probe(config: BusConfig, window_s: float = PROBE_S) -> BenchStatus:
    """Listen to the bench for `window_s`."""
    try:
        bus = open_bus(config)
    except BenchError as exc:
        return BenchStatus(detail=str(exc))
    try:
        client = BenchClient(CanPort(bus))
        end = time.perf_counter() + window_s
        while time.perf_counter() < end:
            client.poll()
            time.sleep(0.005)
    except BenchError as exc:
        return BenchStatus(detail=str(exc))
    finally:
        bus.shutdown()
    if not client.seen:
        return BenchStatus(detail="no frame from the bench")
    latest = client.latest
    state = int(latest.get("BenchState", -1))
    return BenchStatus(
        connected="HEARTBEAT_BENCH" in client.seen or "BENCH_STATUS" in client.seen,
        state=STATES[state] if 0 <= state < len(STATES) else "unknown",
        faults=[name for name in FAULTS if latest.get(name)],
        last_seen=time.time(),
    )


@dataclass(frozen=True)
class Latch:
    """A latched e-stop: since when, and what latched it (a sentence)."""

    since: datetime
    by: str

    def as_json(self) -> dict[str, Any]:
        return {"latched": True, "since": self.since.isoformat(), "by": self.by}


class BenchHandle(Protocol):
    """A bench as the run manager, the followers and the API hold it: one this service reaches
    on its bus (BenchMonitor), or one served by its own agent (service/agents.py RemoteBench)."""

    bench_id: int
    status: BenchStatus
    latch: Latch | None
    busy: threading.Event

    def press(self, by: str) -> str: ...
    def latched(self, by: str) -> None: ...
    def reset(self) -> str: ...
    def from_run(self, run_id: int | None, *, seen: bool, state: str = "running") -> None: ...


class BenchMonitor:
    """One bench's status, probed between runs by a daemon thread."""

    def __init__(self, bench_id: int, config: BusConfig) -> None:
        self.bench_id, self.config = bench_id, config
        self.status = BenchStatus()
        self.line = EStopLine(config)
        self.latch: Latch | None = None
        self.busy = threading.Event()  # a run holds the bench
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"bench-{bench_id}", daemon=True)

    def start(self) -> BenchMonitor:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        self.line.close()

    # -- the e-stop ---------------------------------------------------------------------------
    def press(self, by: str) -> str:
        """E-stop the bench at once; "" or why the frames could not go out. Latched here
        either way: no run launches until a reset."""
        problem = self.line.press()
        self.latched(by)
        return problem

    def latched(self, by: str) -> None:
        """The bench's e-stop is latched (the first cause is kept)."""
        if self.latch is None:
            self.latch = Latch(datetime.now(UTC), by)

    def reset(self) -> str:
        """Ask the bench to clear its latch and confirm it from its status; "" or why not."""
        problem = self.line.reset()
        if problem:
            return problem
        status = probe(self.config, RESET_CONFIRM_S)
        if not status.connected:
            return f"the bench did not answer after the reset: {status.detail}"
        if "FaultEStop" in status.faults:
            return (
                "the bench keeps its e-stop latched: its own e-stop button is still pressed, or "
                "something else on its bus still commands an e-stop"
            )
        self.status, self.latch = status, None
        return ""

    def _run(self) -> None:
        while not self._stop.is_set():
            if not self.busy.is_set():
                status = probe(self.config)
                if not self.busy.is_set():  # a run may have begun while we looked
                    self.status = status
                    if "FaultEStop" in status.faults:
                        self.latched("the bench reports its e-stop latched")
            self._stop.wait(PROBE_EVERY_S)

    def from_run(self, run_id: int | None, *, seen: bool, state: str = "running") -> None:
        """The run manager's report while it holds the bench."""
        self.status = BenchStatus(
            connected=seen or self.status.connected,
            state=state,
            faults=self.status.faults,
            last_seen=time.time() if seen else self.status.last_seen,
            current_run_id=run_id,
        )
