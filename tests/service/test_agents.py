"""The service's side of a bench agent (service/agents.py) and the agent's run relay
(service/agent.py Relay), in process: orders and acknowledgements, messages taken once however
often they come, an agent out of reach, the spool file that keeps a run until it is delivered."""

from __future__ import annotations

import json
import threading

import numpy as np
import pytest

from trackbench.contracts.channels import CHANNELS
from trackbench.contracts.events import Event, EventKind, StopCause
from trackbench.contracts.messages import ChunkMessage, Finished, RunSummary, Unreachable
from trackbench.contracts.wire import encode
from trackbench.service import agents
from trackbench.service.agent import Relay
from trackbench.service.agents import AgentGoneError, RemoteBench, register
from trackbench.service.monitor import BenchStatus
from trackbench.store.db import Store, sqlite_url, upgrade
from trackbench.worker.plan import paper_plan

PLAN = paper_plan()


def chunk(k: int) -> ChunkMessage:
    rows = np.full((40, len(CHANNELS)), float(k))
    return ChunkMessage(rows, [], 1.0 + k)


def finished() -> Finished:
    end = [Event(1.0, EventKind.END, StopCause.END, "plan done")]
    return Finished(RunSummary("completed", end, []))


class Link:
    """The agent's socket as the service sends on it."""

    def __init__(self) -> None:
        self.sent: list[dict] = []

    def __call__(self, message: dict) -> None:
        self.sent.append(message)


def attached() -> tuple[RemoteBench, Link]:
    bench, link = RemoteBench(7, "lab-2"), Link()
    bench.attach(link)
    return bench, link


def run_message(run_id: int, seq: int, message) -> dict:  # type: ignore[no-untyped-def]
    return {"type": "run", "run_id": run_id, "seq": seq, "message": encode(message)}


def test_a_launch_goes_to_the_agent_and_each_message_is_acknowledged_and_taken_once():
    bench, link = attached()
    run = bench.launch(3, PLAN, {"plan": {}, "settings": {}})
    assert link.sent[0]["type"] == "launch" and link.sent[0]["run_id"] == 3
    for seq in (0, 1, 0, 1, 2):  # 0 and 1 again: the agent resent them after a reconnect
        bench.received(run_message(3, seq, chunk(seq)))
    acks = [m["seq"] for m in link.sent if m["type"] == "ack"]
    assert acks == [0, 1, 0, 1, 2]  # every copy acknowledged: the agent may forget it
    taken = [run.next(0.01) for _ in range(4)]
    assert [float(m.rows[0, 1]) for m in taken[:3]] == [0.0, 1.0, 2.0]
    assert taken[3] is None  # connected and quiet: silence, for the hang watch


def test_an_agent_away_makes_its_run_unreachable_not_silent():
    bench, link = attached()
    run = bench.launch(3, PLAN, {})
    bench.detach(link)
    message = run.next(0.01)
    assert isinstance(message, Unreachable) and message.since_s == bench.lost_at
    assert not bench.status.connected and "not connected" in bench.status.detail


def test_a_silent_agent_is_unreachable_even_with_its_socket_open(monkeypatch):
    bench, _ = attached()
    run = bench.launch(3, PLAN, {})
    monkeypatch.setattr(agents, "AGENT_SILENT_S", 0.0)
    assert isinstance(run.next(0.01), Unreachable)


def test_a_finished_run_leaves_the_bench_and_its_late_copies_are_still_acknowledged():
    bench, link = attached()
    run = bench.launch(3, PLAN, {})
    bench.received(run_message(3, 0, finished()))
    assert isinstance(run.next(0.01), Finished) and 3 not in bench.runs
    bench.received(run_message(3, 0, finished()))  # sent again: the ack was lost
    assert [m["seq"] for m in link.sent if m["type"] == "ack"] == [0, 0]
    bench.received(run_message(99, 0, finished()))  # a run this service does not follow
    assert len([m for m in link.sent if m["type"] == "ack"]) == 2  # kept on the agent's disk


def test_orders_to_an_absent_agent_latch_here_and_say_why():
    bench = RemoteBench(7, "lab-2")
    problem = bench.press("tech: bench e-stop")
    assert "not connected" in problem and bench.latch is not None
    assert "tech: bench e-stop" in bench.latch.by
    with pytest.raises(AgentGoneError):
        bench.launch(4, PLAN, {})
    assert bench.runs == {}
    assert "not connected" in bench.reset() and bench.latch is not None


def test_a_reset_clears_the_latch_only_when_the_agent_says_the_bench_confirmed_it():
    bench, link = attached()
    bench.press("tech")
    answers = iter(["the bench keeps its e-stop latched", ""])

    def answer() -> None:
        while not any(m["type"] == "reset" for m in link.sent):
            threading.Event().wait(0.01)
        link.sent.clear()
        bench.received({"type": "reset_done", "problem": next(answers)})

    for expected in ("the bench keeps its e-stop latched", ""):
        helper = threading.Thread(target=answer)
        helper.start()
        assert bench.reset() == expected
        helper.join()
    assert bench.latch is None


def test_the_agents_status_is_the_benchs_and_its_latch_is_kept_until_a_reset():
    bench, _ = attached()
    status = BenchStatus(connected=True, state="ready", last_seen=None).as_json()
    latch = {"latched": True, "since": "2026-12-16T10:00:00+00:00", "by": "the bench's button"}
    bench.received({"type": "status", "status": status, "latch": latch})
    assert bench.status.connected and bench.status.state == "ready"
    assert bench.latch is not None and bench.latch.by == "agent: the bench's button"
    bench.received({"type": "status", "status": status, "latch": None})
    assert bench.latch is not None  # only an audited reset clears it


def test_a_bench_registers_once_and_not_over_the_services_own(tmp_path):
    url = sqlite_url(tmp_path)
    upgrade(url)
    store = Store(url)
    try:
        hello = {"axle": "rigid", "bus": "interface=pcan,channel=PCAN_USBBUS1", "twin": False}
        benches: dict = {}
        first = register(store, benches, "lab-2", hello)
        assert register(store, benches, "lab-2", hello) is first  # a reconnect: the same
        with pytest.raises(ValueError, match="axle"):
            register(store, benches, "lab-3", hello | {"axle": "wobbly"})
        own = register(store, {}, "lab-4", hello)
        with pytest.raises(ValueError, match="own"):
            register(store, {own.bench_id: object()}, "lab-4", hello)
    finally:
        store.close()


def test_the_relay_spools_every_message_and_forgets_the_run_once_delivered(tmp_path):
    spool = tmp_path / "run-5.jsonl"
    relay = Relay(5, None, spool)
    bodies = [relay.add(chunk(k)) for k in range(3)]
    assert [b["seq"] for b in bodies] == [0, 1, 2]
    assert [json.loads(line) for line in spool.read_text().splitlines()] == bodies
    assert not relay.acked(1) and relay.pending() == bodies[2:]
    relay.add(finished())
    assert not relay.acked(2)  # the end is not acknowledged yet
    assert relay.acked(3) and not spool.exists()
