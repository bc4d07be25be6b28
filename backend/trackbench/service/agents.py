"""Benches whose loop runs on their own PC (issue 17): the service's side of a bench agent.

An agent (`trackbench agent`, service/agent.py) owns its bench's worker, bus and e-stop line; it
connects to the service over a WebSocket (api/routers/agents.py) with a token of role `bench`,
whose name is the bench's. To the run manager and the followers a `RemoteBench` is a bench
(`BenchHandle`: status, latch, press, reset) and a `RemoteRun` a worker (`next`, `estop`,
`stop_safely`), so a run on an agent's bench is launched, followed, stored and analysed as one on
the service's own.

The link may go away mid-run. The agent then keeps the bench safe by itself (its service
deadline) and keeps every message; once connected again it sends again what the service has not
acknowledged, in order, and the run goes on where it was (messages carry a sequence number: one
that came already is dropped). While the agent is away its runs answer `Unreachable`, not
silence: the follower records the outage and does not call the run hung; the run's budget still
bounds it.
"""

from __future__ import annotations

import contextlib
import queue
import threading
import time
from collections.abc import Callable
from datetime import UTC, datetime
from typing import Any

from trackbench.bench.errors import BenchError
from trackbench.contracts.messages import Failed, Finished, Unreachable, WorkerMessage
from trackbench.contracts.plans import Plan
from trackbench.contracts.wire import decode
from trackbench.service.bootstrap import ensure_bench
from trackbench.service.monitor import BenchHandle, BenchStatus, Latch
from trackbench.store.db import Store
from trackbench.worker.execute import worker_deadline_s
from trackbench.worker.run import SAFE_STOP_WAIT_S, take_until_end

RESET_ANSWER_S = 3.0  # the agent's reset waits RESET_CONFIRM_S for the bench's status itself
# an agent reports its bench every second (agent.py STATUS_EVERY_S) and a running worker's chunks
# at 25 Hz: silent for this long, the link is down even if its socket has not said so (a pulled
# cable sends no FIN)
AGENT_SILENT_S = 1.5
# the agent watches its worker at HUNG_S; the network and the service's event loop add theirs;
# longer than AGENT_SILENT_S, so that a silent link is an outage before it is a hang
REMOTE_HUNG_S = 2.0

Send = Callable[[dict[str, Any]], None]


AXLES = ("rigid", "independent")


class AgentGoneError(BenchError):
    """The bench's agent is not connected: no order reaches the bench through the service."""


class RemoteBench:
    """A bench served by an agent: what it last reported, and orders sent to it."""

    def __init__(self, bench_id: int, name: str) -> None:
        self.bench_id, self.name = bench_id, name
        self.status = BenchStatus(detail="the bench's agent has not connected yet")
        self.latch: Latch | None = None
        self.busy = threading.Event()  # a run holds the bench
        self.lost_at: float = time.monotonic()  # when the agent was last seen going
        self.heard: float = 0.0  # time.monotonic() of the agent's last message
        self.runs: dict[int, RemoteRun] = {}
        self._send: Send | None = None
        self._finished: set[int] = set()  # runs whose last message has been taken
        self._answers: queue.Queue[str] = queue.Queue()

    # -- the link -----------------------------------------------------------------------------
    def unreachable_since(self) -> float | None:
        """time.monotonic() since which the agent is out of reach (its socket closed, or silent
        for AGENT_SILENT_S), None while it is connected."""
        if self._send is None:
            return self.lost_at
        if time.monotonic() - self.heard > AGENT_SILENT_S:
            return self.heard
        return None

    def attach(self, send: Send) -> None:
        """The agent connected (again): orders go through `send` from now on."""
        self._send, self.heard = send, time.monotonic()

    def detach(self, send: Send) -> None:
        """The agent's socket `send` closed; a newer socket of the same agent stays."""
        if self._send is send:
            self._send = None
            self.lost_at = time.monotonic()
            self.status = BenchStatus(
                faults=self.status.faults,
                last_seen=self.status.last_seen,
                detail="the bench's agent is not connected",
            )

    def order(self, message: dict[str, Any]) -> None:
        """Send `message` to the agent; AgentGoneError when it is not connected."""
        send = self._send
        if send is None:
            raise AgentGoneError(f"the agent of bench {self.name} is not connected")
        send(message)

    def received(self, message: dict[str, Any]) -> None:
        """A message from the agent (api/routers/agents.py); KeyError / ValueError if malformed."""
        kind = message["type"]
        self.heard = time.monotonic()
        if kind == "status":
            self._status(message)
        elif kind == "run":
            self._run_message(message)
        elif kind == "reset_done":
            self._answers.put(str(message["problem"]))
        else:
            raise ValueError(f"no agent message is of type {kind!r}")

    def _status(self, message: dict[str, Any]) -> None:
        s = message["status"]
        age = s.get("heartbeat_age_s")
        self.status = BenchStatus(
            connected=bool(s["connected"]),
            state=str(s["state"]),
            faults=[str(f) for f in s["faults"]],
            last_seen=None if age is None else time.time() - float(age),
            current_run_id=s.get("current_run_id"),
            detail=str(s.get("detail", "")),
        )
        latch = message.get("latch")
        if latch and self.latch is None:  # cleared here only by an audited reset
            self.latch = Latch(datetime.fromisoformat(latch["since"]), f"agent: {latch['by']}")

    def _run_message(self, message: dict[str, Any]) -> None:
        run_id, seq = int(message["run_id"]), int(message["seq"])
        run = self.runs.get(run_id)
        if run is not None:
            run.received(seq, message["message"])
        if run is not None or run_id in self._finished:
            self.order({"type": "ack", "run_id": run_id, "seq": seq})
        # a run this service does not follow (it restarted meanwhile: the run is interrupted)
        # is not acknowledged: its agent keeps the recording on its disk

    # -- what the run manager and the API ask of a bench ----------------------------------------
    def launch(self, run_id: int, plan: Plan, order: dict[str, Any]) -> RemoteRun:
        run = RemoteRun(self, run_id, plan)
        self.runs[run_id] = run
        try:
            self.order({"type": "launch", "run_id": run_id, **order})
        except AgentGoneError:
            self.runs.pop(run_id, None)
            raise
        return run

    def ended(self, run_id: int) -> None:
        self.runs.pop(run_id, None)
        self._finished.add(run_id)

    def press(self, by: str) -> str:
        """The bench's e-stop, through its agent; latched here either way."""
        self.latched(by)
        try:
            self.order({"type": "estop", "by": by})
        except AgentGoneError as exc:
            return f"{exc}; its agent stops the bench by itself when the service goes away"
        return ""

    def latched(self, by: str) -> None:
        if self.latch is None:
            self.latch = Latch(datetime.now(UTC), by)

    def reset(self) -> str:
        """Ask the agent to reset the bench's e-stop; "" once the bench has confirmed it."""
        with contextlib.suppress(queue.Empty):
            while True:
                self._answers.get_nowait()  # an answer to an earlier reset that came late
        try:
            self.order({"type": "reset"})
            problem = self._answers.get(timeout=RESET_ANSWER_S)
        except AgentGoneError as exc:
            return str(exc)
        except queue.Empty:
            return f"the agent of bench {self.name} did not answer the reset"
        if not problem:
            self.latch = None
        return problem

    def from_run(self, run_id: int | None, *, seen: bool, state: str = "running") -> None:
        """The followers' report: the agent's own status is the bench's, so nothing to add."""


class RemoteRun:
    """A run's worker on an agent's PC, as a follower sees a worker."""

    hung_s = REMOTE_HUNG_S

    def __init__(self, bench: RemoteBench, run_id: int, plan: Plan) -> None:
        self.bench, self.run_id, self.plan = bench, run_id, plan
        self._messages: queue.Queue[WorkerMessage] = queue.Queue()
        self._last_seq = -1
        self._deadline = time.monotonic() + worker_deadline_s(plan)

    def received(self, seq: int, body: dict[str, Any]) -> None:
        if seq <= self._last_seq:
            return  # sent again after a reconnect: taken already
        self._messages.put(decode(body, self.plan))
        self._last_seq = seq

    def next(self, timeout_s: float = 1.0) -> WorkerMessage | Unreachable | None:
        """The next message; `Unreachable` while the agent is away; BenchError past the run's
        budget (as a local worker's)."""
        try:
            message = self._messages.get(timeout=timeout_s)
        except queue.Empty:
            if time.monotonic() > self._deadline:
                raise BenchError("the agent's worker did not finish in time") from None
            since = self.bench.unreachable_since()
            return None if since is None else Unreachable(since)
        if isinstance(message, Finished | Failed):
            self.bench.ended(self.run_id)
        return message

    def estop(self) -> None:
        self.order("estop")

    def abort(self) -> None:
        self.order("abort")

    def hold(self) -> None:
        self.order("hold")

    def resume(self) -> None:
        self.order("resume")

    def order(self, order: str) -> None:
        """An order for the run's loop, through its agent (as BenchRun.order through a pipe)."""
        with contextlib.suppress(AgentGoneError):  # away: its agent keeps the bench safe
            self.bench.order({"type": "order", "run_id": self.run_id, "order": order})

    def stop_safely(self, timeout_s: float = SAFE_STOP_WAIT_S) -> list[WorkerMessage]:
        """E-stop and take the messages until the worker finished, or `timeout_s`."""
        self.estop()
        taken = take_until_end(self.next, timeout_s)
        self.bench.ended(self.run_id)
        return taken


def register(
    store: Store, benches: dict[int, BenchHandle], name: str, hello: dict[str, Any]
) -> RemoteBench:
    """The bench `name` (its agent's token's name) as its agent's hello describes it, stored
    and in `benches`; the same RemoteBench again on a reconnect, its runs kept. ValueError when
    the hello is malformed or `name` is a bench this service reaches on its own bus."""
    axle, bus, twin = hello["axle"], str(hello["bus"]), bool(hello["twin"])
    if axle not in AXLES:
        raise ValueError(f"axle: one of {', '.join(AXLES)}, not {axle!r}")
    bench_id = ensure_bench(store, name, bus, axle, twin)
    bench = benches.get(bench_id)
    if bench is not None and not isinstance(bench, RemoteBench):
        raise ValueError(f"bench {name} is this service's own: its agent cannot serve it")
    if bench is None:
        bench = benches[bench_id] = RemoteBench(bench_id, name)
    return bench
