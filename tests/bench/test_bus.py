"""The bus factory and the loopback hub."""

from __future__ import annotations

import json
import socket
import time

import pytest

from trackbench.bench.bus import HUB_SECRET_ENV, BusConfig, open_bus
from trackbench.bench.errors import BusConfigError
from trackbench.bench.hub import HubThread
from trackbench.bench.protocol import Protocol


def test_configuration_from_key_values_and_from_json(tmp_path):
    config = BusConfig.parse("interface=pcan,channel=PCAN_USBBUS1,bitrate=500000")
    assert (config.interface, config.channel, config.bitrate, config.options) == (
        "pcan",
        "PCAN_USBBUS1",
        500_000,
        {},
    )
    path = tmp_path / "bus.json"
    path.write_text(json.dumps({"interface": "socketcand", "port": 1234}))
    hub = BusConfig.parse(str(path))
    assert hub.options == {"host": "127.0.0.1", "port": 1234}
    assert BusConfig.parse(hub.describe()) == hub


@pytest.mark.parametrize(
    ("text", "message"),
    [("interface=carrier_pigeon", "interface"), ("bitrate=5", "bitrate"), ("channel", "key=value")],
)
def test_bad_configuration_names_the_key(text, message):
    with pytest.raises(BusConfigError, match=message):
        BusConfig.parse(text)


def test_the_hub_refuses_a_non_loopback_address():
    with pytest.raises(BusConfigError, match="loopback"):
        HubThread("0.0.0.0")


def test_frames_cross_the_hub_between_clients_and_not_back():
    protocol = Protocol()
    with HubThread() as hub:
        a, b = open_bus(BusConfig.hub(hub.port)), open_bus(BusConfig.hub(hub.port))
        try:
            time.sleep(0.05)
            sent = protocol.encode("HEARTBEAT_WORKER", {"WorkerAlive": 7})
            a.send(sent)
            got = b.recv(2.0)
            assert got is not None and protocol.decode(got).signals == {"WorkerAlive": 7}
            assert a.recv(0.1) is None  # a bus does not echo a node's own frames
            assert hub.hub.stats.frames == 1
        finally:
            a.shutdown()
            b.shutdown()


def test_opening_a_bus_that_is_not_there_fails_at_once():
    with HubThread() as hub:
        port = hub.port  # a port that was free a moment ago and is closed now
    # our probe's sentence, not python-can's TimeoutError after its 10 s of retries
    with pytest.raises(BusConfigError, match=f"no socketcand server at 127.0.0.1:{port}"):
        open_bus(BusConfig.hub(port))


def _raw(port: int, *commands: str) -> list[str]:
    """A local process speaking socketcand by hand: each command's answer (or "" if none)."""
    answers = []
    with socket.create_connection(("127.0.0.1", port), timeout=2.0) as raw:
        raw.recv(64)  # < hi >
        for command in commands:
            raw.sendall(command.encode())
            try:
                answers.append(raw.recv(256).decode())
            except TimeoutError:
                answers.append("")
            raw.settimeout(0.3)
    return answers


def test_a_hub_with_a_secret_admits_only_clients_that_know_it(monkeypatch):
    """Issue 15: another local process cannot drive the bench through the hub."""
    protocol = Protocol()
    with HubThread(secret="s3cret") as hub:
        monkeypatch.setenv(HUB_SECRET_ENV, "s3cret")  # this process is one of the service's
        listener = open_bus(BusConfig.hub(hub.port))
        try:
            time.sleep(0.05)
            answers = _raw(
                hub.port,
                "< send 010 1 01 >",  # nothing before a channel is open
                "< rawmode >",
                "< open trackbench0 >",  # the channel without the secret
                "< send 010 1 01 >",
            )
            assert answers[0] == "< error open a channel first >"
            assert answers[1] == "< error open a channel first >"
            assert answers[2] == "< error unknown channel >"
            assert answers[3] == "< error open a channel first >"
            assert listener.recv(0.2) is None and hub.hub.stats.frames == 0
            sender = open_bus(BusConfig.hub(hub.port))
            try:
                sender.send(protocol.encode("HEARTBEAT_WORKER", {"WorkerAlive": 3}))
                got = listener.recv(2.0)
                assert got is not None and protocol.decode(got).signals == {"WorkerAlive": 3}
            finally:
                sender.shutdown()
        finally:
            listener.shutdown()


def test_what_a_client_sends_with_its_rawmode_waits_until_it_can_hear_the_answer():
    """A worker asks for lockstep the moment its bus is open, and the twin answers at once: the
    hub holds a client's commands after `rawmode` for the grace in which it does not listen yet,
    or the answer would go to a client not yet hearing (a run would wait 5 s and give up)."""
    protocol = Protocol()
    with HubThread() as hub:
        answerer = open_bus(BusConfig.hub(hub.port))
        try:
            time.sleep(0.05)
            with socket.create_connection(("127.0.0.1", hub.port), timeout=2.0) as asker:
                asker.recv(64)  # < hi >
                asker.sendall(b"< open trackbench0 >< rawmode >< send 700 1 05 >")
                question = answerer.recv(2.0)
                assert question is not None and question.arbitration_id == 0x700
                answer = protocol.encode("HEARTBEAT_BENCH", {"BenchAlive": 9})
                answerer.send(answer)  # within the grace had the question not waited
                heard = b""
                while b"< frame 701" not in heard:
                    heard += asker.recv(256)  # a timeout here fails the test
        finally:
            answerer.shutdown()
