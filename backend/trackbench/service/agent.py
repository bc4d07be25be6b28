"""The bench agent (issue 17): `trackbench agent` on the PC wired to a bench's CAN adapter.

It owns the bench: its monitor and e-stop line (service/monitor.py) and, for each run the
service launches, the same worker process as an embedded bench's (worker/run.py BenchRun: the
1 kHz loop and its safety). It connects to the service (api/routers/agents.py) and relays: the
service's orders to the worker and the bench, the worker's messages to the service.

Safety does not depend on the link. The worker keeps its own (limits, the bench link, its
safe state); the agent adds two watches of its own, checked at least every `WATCH_S`:
- a worker silent for HUNG_S once its loop runs is hung: the bench is e-stopped on its line;
- a service unheard for `service_timeout_s` (it pings every 0.25 s) is gone: the worker is
  ordered into the safe state a dead parent would get (StopCause.SERVICE_LOST).
Every worker message is numbered and appended to the run's spool file before it is sent, and
kept until the service acknowledges it; after a reconnect the unacknowledged ones go again, in
order, so a run whose link was cut arrives complete. A spool file is removed once the run's last
message is acknowledged; one the service never acknowledged stays on disk.
"""

from __future__ import annotations

import contextlib
import json
import logging
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from websockets.exceptions import ConnectionClosed, InvalidHandshake, InvalidURI
from websockets.sync.client import connect
from websockets.sync.connection import Connection

from trackbench.bench.bus import BusConfig
from trackbench.bench.errors import BenchError
from trackbench.contracts.channels import COLUMN
from trackbench.contracts.events import EventKind, StopCause
from trackbench.contracts.messages import ChunkMessage, Failed, Finished, Started, WorkerMessage
from trackbench.contracts.wire import SERVICE_TIMEOUT_S, encode
from trackbench.service.admission import loop_settings
from trackbench.service.monitor import BenchMonitor
from trackbench.worker.plan import parse_plan
from trackbench.worker.run import HUNG_S, BenchRun

log = logging.getLogger(__name__)

WATCH_S = 0.01  # the watches' period: the safe state ordered ≤ 10 ms after its deadline
STATUS_EVERY_S = 1.0  # the bench's status to the service, as the service's monitor probes it
RECONNECT_S = (0.5, 5.0)  # the wait before connecting again: doubled from the first to the cap
OPEN_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class AgentSettings:
    service_url: str  # ws(s)://host:port/api/v1/agents/link
    token: str
    bus: BusConfig
    axle: str
    twin: bool  # the bench is an embedded twin (it offers the lockstep clock)
    spool_dir: Path
    service_timeout_s: float = SERVICE_TIMEOUT_S


@dataclass
class Relay:
    """One run's worker and its messages not yet acknowledged by the service (in memory and
    in the run's spool file, one JSON line each)."""

    run_id: int
    worker: BenchRun | None  # None: the run could not start here
    spool: Path
    unacked: deque[tuple[int, dict[str, Any]]] = field(default_factory=deque)
    seq: int = 0
    done: bool = False  # its last message (Finished or Failed) is in
    deadline_at: float | None = None  # time.time() the service's silence passed its timeout
    lock: threading.Lock = field(default_factory=threading.Lock)

    def add(self, message: WorkerMessage) -> dict[str, Any]:
        """Number, keep and spool `message`; the run message to send."""
        body = {"type": "run", "run_id": self.run_id, "seq": self.seq, "message": encode(message)}
        with self.lock:
            with self.spool.open("a") as file:
                file.write(json.dumps(body) + "\n")
            self.unacked.append((self.seq, body))
            self.seq += 1
            self.done = isinstance(message, Finished | Failed)
        return body

    def acked(self, seq: int) -> bool:
        """Drop what the service has up to `seq`; True once the run is wholly delivered."""
        with self.lock:
            while self.unacked and self.unacked[0][0] <= seq:
                self.unacked.popleft()
            delivered = self.done and not self.unacked
        if delivered:
            self.spool.unlink(missing_ok=True)
        return delivered

    def pending(self) -> list[dict[str, Any]]:
        with self.lock:
            return [body for _, body in self.unacked]


class Agent:
    """Serves one bench to one service until `stop` is set."""

    def __init__(self, settings: AgentSettings) -> None:
        self.settings = settings
        self.monitor = BenchMonitor(0, settings.bus)
        self.relays: dict[int, Relay] = {}
        self.heard = time.monotonic()  # the service's last message
        self.connections = 0
        self._ws: Connection | None = None
        self._send_lock = threading.Lock()
        settings.spool_dir.mkdir(parents=True, exist_ok=True)

    # -- the link ---------------------------------------------------------------------------
    def serve(self, stop: threading.Event) -> None:
        """Connect, serve, connect again when the link goes, until `stop`; the bench is kept
        safe meanwhile by the watches of each run. At the end a run still going is stopped
        safely before the agent leaves."""
        self.monitor.start()
        wait = RECONNECT_S[0]
        try:
            while not stop.is_set():
                if self._connect(stop):
                    wait = RECONNECT_S[0]
                stop.wait(wait)
                wait = min(2 * wait, RECONNECT_S[1])
        finally:
            self._ws = None
            for relay in list(self.relays.values()):
                if relay.worker is not None:
                    relay.worker.stop_safely()
            self.monitor.stop()

    def _connect(self, stop: threading.Event) -> bool:
        """One connection to the service, served until it ends; whether it was made."""
        try:
            with connect(
                self.settings.service_url,
                additional_headers={"Authorization": f"Bearer {self.settings.token}"},
                proxy=None,  # a lab's HTTP proxy settings are not for the bench's link
                open_timeout=OPEN_TIMEOUT_S,
                ping_interval=None,  # the service pings; its silence is the timeout
                max_size=None,
            ) as ws:
                self._session(ws, stop)
                return True
        except (OSError, ConnectionClosed, InvalidHandshake, InvalidURI, TimeoutError) as exc:
            log.warning("the service's link: %s", exc)
            return False

    def _session(self, ws: Connection, stop: threading.Event) -> None:
        hello = {
            "type": "hello",
            "axle": self.settings.axle,
            "bus": self.settings.bus.describe(),
            "twin": self.settings.twin,
        }
        ws.send(json.dumps(hello))
        welcome = json.loads(ws.recv(OPEN_TIMEOUT_S))
        if welcome.get("type") != "welcome":
            raise ConnectionClosed(None, None)
        self.heard = time.monotonic()
        self.connections += 1
        with self._send_lock:
            self._ws = ws
            for relay in list(self.relays.values()):  # what the service has not acknowledged
                for body in relay.pending():
                    ws.send(json.dumps(body))
        status = threading.Thread(target=self._report, args=(ws, stop), daemon=True)
        status.start()
        try:
            while not stop.is_set():
                with contextlib.suppress(TimeoutError):
                    self._take(json.loads(ws.recv(0.25)))
                if time.monotonic() - self.heard > self.settings.service_timeout_s:
                    log.warning("the service is silent: connecting again")
                    return  # a link that died without closing (a cable pulled)
        finally:
            with self._send_lock:
                self._ws = None

    def send(self, message: dict[str, Any]) -> None:
        """To the service if it is connected; a run's messages are kept for later anyway."""
        with self._send_lock:
            if self._ws is None:
                return
            try:
                self._ws.send(json.dumps(message))
            except (ConnectionClosed, OSError):
                self._ws = None

    def _report(self, ws: Connection, stop: threading.Event) -> None:
        while not stop.is_set() and self._ws is ws:
            latch = self.monitor.latch
            self.send(
                {
                    "type": "status",
                    "status": self.monitor.status.as_json(),
                    "latch": latch.as_json() if latch else None,
                }
            )
            stop.wait(STATUS_EVERY_S)

    # -- the service's orders -----------------------------------------------------------------
    def _take(self, message: dict[str, Any]) -> None:
        self.heard = time.monotonic()
        kind = message.get("type")
        if kind == "ack":
            relay = self.relays.get(int(message["run_id"]))
            if relay is not None and relay.acked(int(message["seq"])):
                self.relays.pop(relay.run_id, None)
        elif kind == "launch":
            self._launch(message)
        elif kind == "order":
            relay = self.relays.get(int(message["run_id"]))
            if relay is not None and relay.worker is not None:
                relay.worker.order(str(message["order"]))
        elif kind == "estop":
            self.monitor.press(str(message["by"]))
            for relay in list(self.relays.values()):
                if relay.worker is not None:
                    relay.worker.estop()
        elif kind == "reset":
            running = [r.run_id for r in self.relays.values() if not r.done]
            problem = f"run {running[0]} is still on the bench" if running else self.monitor.reset()
            self.send({"type": "reset_done", "problem": problem})

    def _launch(self, order: dict[str, Any]) -> None:
        run_id = int(order["run_id"])
        spool = self.settings.spool_dir / f"run-{run_id}.jsonl"
        busy = next((r.run_id for r in self.relays.values() if not r.done), None)
        try:
            if busy is not None:
                raise BenchError(f"the bench's agent is running run {busy}")
            plan = parse_plan(order["plan"], order["plan_name"])
            worker = BenchRun(plan, loop_settings(order), self.settings.bus)
        except (BenchError, KeyError, ValueError) as exc:
            failed = Relay(run_id, None, spool)
            self.relays[run_id] = failed
            self.send(failed.add(Failed(f"the agent could not start the run: {exc}")))
            return
        relay = self.relays[run_id] = Relay(run_id, worker, spool)
        threading.Thread(target=self._pump, args=(relay,), name=f"relay-{run_id}").start()

    # -- a run ------------------------------------------------------------------------------
    def _pump(self, relay: Relay) -> None:
        """The worker's messages to the service, and the two watches, until its last message."""
        worker = relay.worker
        assert worker is not None
        self.monitor.busy.set()
        heard_worker, started = time.monotonic(), False
        try:
            while True:
                self._watch_service(relay, worker)
                try:
                    message = worker.next(WATCH_S)
                except BenchError as exc:
                    self.monitor.press(f"agent: run {relay.run_id}'s worker is gone")
                    self.send(relay.add(Failed(str(exc))))
                    return
                now = time.monotonic()
                if message is None:
                    if started and now - heard_worker > HUNG_S:
                        self.monitor.press(f"agent: run {relay.run_id}'s worker is hung")
                        heard_worker = now
                    continue
                heard_worker, started = now, started or isinstance(message, Started)
                if isinstance(message, ChunkMessage):
                    self.monitor.from_run(relay.run_id, seen=True)
                    self._log_safe_state(relay, message)
                self.send(relay.add(message))
                if relay.done:
                    return
        finally:
            self.monitor.busy.clear()

    def _watch_service(self, relay: Relay, worker: BenchRun) -> None:
        silent_s = time.monotonic() - self.heard
        late_s = silent_s - self.settings.service_timeout_s
        if relay.deadline_at is None and late_s > 0:
            worker.service_lost()
            relay.deadline_at = time.time() - late_s
            log.warning(
                "run %s: no word from the service for %.2f s: safe state ordered %.1f ms after "
                "the deadline",
                relay.run_id,
                silent_s,
                1e3 * late_s,
            )

    @staticmethod
    def _log_safe_state(relay: Relay, chunk: ChunkMessage) -> None:
        """When the safe state for the service's silence began, after its deadline: the event's
        run time placed on the wall clock by its chunk's hand-on (the loop paced to real time)."""
        for event in chunk.events:
            if relay.deadline_at is None or event.kind != EventKind.SAFE_STATE:
                continue
            if event.cause == StopCause.SERVICE_LOST:
                newest_s = float(chunk.rows[-1, COLUMN["t_s"]])
                began = chunk.wall_s - (newest_s - event.t_s)
                log.warning(
                    "run %s: safe state %.1f ms after the service deadline",
                    relay.run_id,
                    1e3 * (began - relay.deadline_at),
                )
