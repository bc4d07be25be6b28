"""The DBC: every frame round-trips, bad frames are told apart, the bus load fits."""

from __future__ import annotations

import can
import pytest
from numpy.testing import assert_allclose

from trackbench.bench.errors import OutOfRangeError, UnknownFrameError, WrongLengthError
from trackbench.bench.protocol import Protocol, frame_bits

P = Protocol()


@pytest.mark.parametrize("message", P.database.messages, ids=lambda m: m.name)
def test_every_frame_round_trips_at_both_ends_of_its_ranges(message):
    for end in ("minimum", "maximum"):
        values = {s.name: getattr(s, end) for s in message.signals}
        decoded = P.decode(P.encode(message.name, values))
        assert decoded.name == message.name
        for signal in message.signals:
            assert_allclose(decoded.signals[signal.name], values[signal.name], atol=signal.scale)


def test_every_frame_has_a_single_sender_and_all_but_three_event_frames_a_cycle_time():
    for m in P.database.messages:
        assert len(m.senders) == 1, m.name
    event_only = {m.name for m in P.database.messages if not m.cycle_time}
    assert event_only == {"ESTOP_RESET", "TWIN_CLOCK", "TWIN_TRUTH"}


def test_bus_load_at_1_khz_stays_under_60_percent():
    """Issue 4: ≤ 60 % of 1 Mbit/s classic CAN, worst-case bit stuffing."""
    load = P.bus_load(1_000_000)
    assert load <= 0.60
    assert_allclose(load, 0.47026, rtol=1e-4)


def test_worst_case_frame_lengths():
    # Davis et al. 2007: 8 data bytes, standard id → 135 bits with the 3-bit interframe space
    assert frame_bits(8) == 132  # their formula without the interframe space: 64 + 44 + 24
    assert frame_bits(0) == 52
    assert frame_bits(8, extended_id=True) == 157


def test_unknown_id_wrong_dlc_and_out_of_range_are_distinguished():
    with pytest.raises(UnknownFrameError):
        P.decode(can.Message(arbitration_id=0x555, data=b"\0" * 8, is_extended_id=False))
    with pytest.raises(WrongLengthError, match="MOTOR_CMD"):
        P.decode(can.Message(arbitration_id=0x100, data=b"\0" * 2, is_extended_id=False))
    raw = bytearray(
        P.encode(
            "MEAS_SLOW_LEFT",
            {
                "LinePressureLeft": 1,
                "RetarderTorqueLeft": 0,
                "MotorTorqueFbLeft": 0,
                "DiscTempLeft": 30,
            },
        ).data
    )
    raw[0:2] = (60_000).to_bytes(2, "little")  # 60 MPa: beyond the DBC's 40 MPa
    with pytest.raises(OutOfRangeError, match="LinePressureLeft"):
        P.decode(can.Message(arbitration_id=0x200, data=raw, is_extended_id=False))


def test_encoding_refuses_out_of_range_unless_saturating():
    values = {"SpindleSpeedLeft": 9000.0, "BrakeTorqueLeft": 0.0, "FastCounterLeft": 0}
    with pytest.raises(Exception, match="SpindleSpeedLeft"):
        P.encode("MEAS_FAST_LEFT", values)
    decoded = P.decode(P.encode("MEAS_FAST_LEFT", values, saturate=True))
    assert decoded.signals["SpindleSpeedLeft"] == 5000.0


def test_alive_counters_come_from_the_dbc():
    assert P.alive_counter("MOTOR_CMD") == ("MotorCmdCounter", 16)
    assert P.alive_counter("HEARTBEAT_BENCH") == ("BenchAlive", 256)
    assert P.alive_counter("BRAKE_CMD") is None
