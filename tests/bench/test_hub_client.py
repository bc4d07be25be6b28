"""Our own socketcand clients against the real hub: the twin's HubPort and the e-stop's SendPort."""

from __future__ import annotations

import time

import can
import pytest

from trackbench.bench.bus import BusConfig, open_bus
from trackbench.bench.errors import BenchError
from trackbench.bench.hub import HubThread
from trackbench.bench.hub_client import HubPort, SendPort, frame_message, split_commands
from trackbench.bench.protocol import Protocol, frame_bits

PROTOCOL = Protocol()
FAST = {"SpindleSpeedLeft": 1234.5, "BrakeTorqueLeft": 345.6, "FastCounterLeft": 3}


def _listening(port: int) -> can.BusABC:
    bus = open_bus(BusConfig.hub(port))
    time.sleep(0.05)  # the hub's raw-mode grace
    return bus


def test_the_twins_frames_wait_for_flush_and_then_arrive_together_in_order():
    with HubThread() as hub:
        listener = _listening(hub.port)
        twin = HubPort("127.0.0.1", hub.port, "trackbench0")
        try:
            twin.send("MEAS_FAST_LEFT", FAST)
            twin.send("CHAMBER", {"ChamberTorque": -250.0, "ChamberCounter": 3})
            assert listener.recv(0.1) is None  # held
            twin.flush()
            got = [listener.recv(2.0), listener.recv(2.0)]
            names = [PROTOCOL.decode(msg).name for msg in got if msg is not None]
            assert names == ["MEAS_FAST_LEFT", "CHAMBER"]
            assert PROTOCOL.decode(got[0]).signals == pytest.approx(FAST, abs=0.1)
            assert hub.hub.stats.frames == 2
            twin.flush()  # nothing held: nothing sent
            assert listener.recv(0.1) is None
            bits = frame_bits(PROTOCOL.length("MEAS_FAST_LEFT")) + frame_bits(3)
            assert twin.traffic() == (2, bits)
        finally:
            twin.close()
            listener.shutdown()


def test_the_twin_reads_the_bus_decoded_and_counts_what_it_rejects():
    with HubThread() as hub:
        twin = HubPort("127.0.0.1", hub.port, "trackbench0")
        time.sleep(0.05)
        worker = open_bus(BusConfig.hub(hub.port))
        try:
            assert twin.recv(0.05) is None
            worker.send(can.Message(arbitration_id=0x7FE, data=b"\x01", is_extended_id=False))
            worker.send(PROTOCOL.encode("HEARTBEAT_WORKER", {"WorkerAlive": 5}))
            frame = twin.recv(2.0)
            assert frame is not None and frame.name == "HEARTBEAT_WORKER"
            assert frame.signals == {"WorkerAlive": 5} and frame.timestamp > 0
            assert twin.rejected == {"unknown_id": 1}
        finally:
            worker.shutdown()
            twin.close()


def test_a_hub_gone_is_a_bench_error_not_silence():
    with HubThread() as hub:
        twin = HubPort("127.0.0.1", hub.port, "trackbench0")
    try:
        with pytest.raises(BenchError, match="the hub closed the connection"):
            twin.recv(2.0)
    finally:
        twin.close()
    with pytest.raises(BenchError, match="no socketcand server"):
        HubPort("127.0.0.1", hub.port, "trackbench0")


def test_the_e_stop_line_sends_at_once_and_hears_nothing():
    with HubThread() as hub:
        listener = _listening(hub.port)
        line = SendPort("127.0.0.1", hub.port, "trackbench0")
        try:
            line.send("ESTOP_WORKER", {"EStopCommand": 1, "EStopCause": 2, "EStopWorkerCounter": 0})
            got = listener.recv(2.0)
            assert got is not None and PROTOCOL.decode(got).signals["EStopCommand"] == 1
            listener.send(PROTOCOL.encode("HEARTBEAT_BENCH", {"BenchAlive": 1}))
            assert line.recv(0.1) is None
        finally:
            line.close()
            listener.shutdown()


def test_lines_split_and_parse_as_the_hub_writes_them():
    commands, rest = split_commands(b"x < ok >< frame 110 1.5 0A0B >< fra")
    assert commands == [b"< ok >", b"< frame 110 1.5 0A0B >"] and rest == b"< fra"
    assert split_commands(b"noise")[1] == b""  # no command begun: nothing kept
    msg = frame_message(commands[1])
    assert msg is not None and (msg.arbitration_id, bytes(msg.data)) == (0x110, b"\x0a\x0b")
    assert msg.timestamp == 1.5 and not msg.is_extended_id
    assert frame_message(b"< ok >") is None
    assert frame_message(b"< frame 110 1.5 0G >") is None
