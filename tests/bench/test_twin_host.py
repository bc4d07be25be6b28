"""The twin as its hub's local node (bench/twin_host.py): in-process, and in `trackbench twin`."""

from __future__ import annotations

import socket
import time

import can
import pytest

from trackbench.bench.hub import Hub
from trackbench.bench.protocol import Protocol, frame_bits
from trackbench.bench.twin_host import LocalPort

P = Protocol()


def _line(name: str, values: dict[str, float]) -> bytes:
    msg = P.encode(name, values)
    return f"< send {msg.arbitration_id:03X} {msg.dlc:X} {bytes(msg.data).hex(' ')} >".encode()


def test_a_local_node_hears_the_others_decoded_and_is_heard_only_at_flush():
    hub = Hub()
    twin, other = LocalPort(hub), LocalPort(hub)
    twin.send("HEARTBEAT_BENCH", {"BenchAlive": 7})
    twin.send("CHAMBER", {"ChamberTorque": -250.0, "ChamberCounter": 3})
    assert other.recv() is None  # held
    twin.flush()
    got = [other.recv(), other.recv(), other.recv()]
    assert [f.name if f else None for f in got] == ["HEARTBEAT_BENCH", "CHAMBER", None]
    assert got[1] is not None and got[1].signals["ChamberTorque"] == pytest.approx(-250.0)
    assert twin.recv() is None  # a node does not hear itself
    assert hub.stats.frames == 2 and other.traffic() == twin.traffic() == (
        2,
        frame_bits(1) + frame_bits(3),
    )
    twin.flush()  # nothing held, nothing sent
    assert hub.stats.frames == 2


def test_a_local_node_counts_what_it_rejects_and_is_told_of_each_arrival():
    hub = Hub()
    twin, worker = LocalPort(hub), LocalPort(hub)
    arrivals = []
    twin.arrived = lambda: arrivals.append(twin.traffic()[0])
    worker.send("HEARTBEAT_WORKER", {"WorkerAlive": 5})
    worker.flush()
    hub.broadcast(worker, [(b"7FE", b"\x01"), (b"700", b"\x01\x02")])  # unknown; wrong length
    assert arrivals == [1, 3]
    frame = twin.recv()
    assert frame is not None and frame.signals == {"WorkerAlive": 5} and frame.timestamp > 0
    assert twin.recv() is None
    assert twin.rejected == {"unknown_id": 1, "wrong_dlc": 1}


def _raw_client(port: int) -> socket.socket:
    """A worker speaking socketcand by hand, in raw mode, its grace waited out."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=2.0)
    sock.recv(64)  # < hi >
    sock.sendall(b"< open trackbench0 >")
    sock.recv(64)
    sock.sendall(b"< rawmode >")
    sock.recv(64)
    time.sleep(0.05)
    return sock


@pytest.mark.system
def test_in_lockstep_a_periods_answers_come_in_one_write_after_the_command(twin):
    """One write a period (a wake-up of the worker, not three); and a third client on the bus
    hears each MOTOR_CMD before the answers it caused."""
    bench = twin()
    listener = bench.bus()
    worker = _raw_client(bench.config.options["port"])
    clock = {"TwinClock": 1, "TwinPeriodUs": 1000, "TwinSeed": 0}
    worker.sendall(_line("TWIN_CLOCK", clock))
    time.sleep(0.2)
    worker.settimeout(0.2)
    try:
        while worker.recv(65536):  # the restarted twin's state: not this test's
            pass
    except TimeoutError:
        pass
    worker.settimeout(2.0)
    command = {"MotorTorqueCmdLeft": 0, "MotorTorqueCmdRight": 0, "MotorEnable": 0}
    for k in range(1, 6):
        worker.sendall(_line("MOTOR_CMD", {**command, "MotorCmdCounter": k}))
        first = worker.recv(65536)
        assert [
            first.count(b"< frame %X " % P.frame_id(name)) for name in P.lockstep_answers()
        ] == [1, 1, 1], first
    worker.close()
    heard = []
    end = time.perf_counter() + 0.5  # the twin's own clock resumes only 1 s after the last
    while time.perf_counter() < end and (msg := listener.recv(0.1)) is not None:
        heard.append(msg)
    order = [P.decode(msg) for msg in heard if msg.arbitration_id in (0x100, 0x120)]
    first_command = next(i for i, f in enumerate(order) if f.name == "MOTOR_CMD")
    order = order[first_command : first_command + 10]  # the twin's own clock after them
    counters = [f.signals.get("MotorCmdCounter", f.signals.get("ChamberCounter")) for f in order]
    assert list(zip([f.name for f in order], counters, strict=True)) == [
        (name, k) for k in range(1, 6) for name in ("MOTOR_CMD", "CHAMBER")
    ]


@pytest.mark.system
def test_the_twins_hub_relays_between_other_clients_on_either_clock(twin):
    for clock in ("realtime", "lockstep"):
        bench = twin("--clock", clock)
        a, b = bench.bus(), bench.bus()
        time.sleep(0.05)
        a.send(can.Message(arbitration_id=0x7F0, data=b"\x01\x02", is_extended_id=False))
        heard = [msg for _ in range(200) if (msg := b.recv(0.01)) is not None]
        assert any(msg.arbitration_id == 0x7F0 for msg in heard), clock
        port = bench.config.options["port"]
        bench.stop()
        with pytest.raises(OSError):  # the hub went with its twin
            socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
