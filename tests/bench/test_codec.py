"""The compiled codec against cantools itself: the same bytes, the same values, for every frame."""

from __future__ import annotations

import cantools
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackbench.bench.codec import EncodeError, FrameCodec
from trackbench.bench.errors import OutOfRangeError
from trackbench.bench.protocol import Protocol

P = Protocol()
MESSAGES = P.database.messages


def _values(message):
    """Physical values for every signal of `message` inside its DBC range (any float)."""
    return st.fixed_dictionaries(
        {
            s.name: st.floats(s.minimum, s.maximum, allow_nan=False, allow_infinity=False)
            for s in message.signals
        }
    )


@pytest.mark.parametrize("message", MESSAGES, ids=lambda m: m.name)
@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_encode_decode_and_quantise_agree_with_cantools(message, data):
    values = data.draw(_values(message))
    codec = FrameCodec(message)
    payload = codec.encode(values)
    assert payload == message.encode(values, scaling=True, strict=True)
    expected = message.decode(payload, decode_choices=False, scaling=True)
    decoded = codec.decode(payload)
    assert decoded == expected
    assert [type(v) for v in decoded.values()] == [type(v) for v in expected.values()]
    assert codec.quantise(values) == decoded  # bit for bit: the in-process link's frames


@pytest.mark.parametrize("message", MESSAGES, ids=lambda m: m.name)
@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_any_payload_decodes_as_cantools_does_or_is_out_of_range(message, data):
    payload = data.draw(st.binary(min_size=message.length, max_size=message.length))
    expected = message.decode(payload, decode_choices=False, scaling=True)
    in_range = all(
        s.minimum <= expected[s.name] <= s.maximum for s in message.signals if s.name in expected
    )
    if in_range:
        assert FrameCodec(message).decode(payload) == expected
    else:
        with pytest.raises(OutOfRangeError, match=message.name):
            FrameCodec(message).decode(payload)


def test_out_of_range_raises_naming_the_signal_unless_saturating():
    codec = FrameCodec(P.message("MEAS_FAST_LEFT"))
    values = {"SpindleSpeedLeft": 9000.0, "BrakeTorqueLeft": -20_000.0, "FastCounterLeft": 3}
    with pytest.raises(EncodeError, match=r"SpindleSpeedLeft: expected a value in \[-5000"):
        codec.encode(values)
    assert codec.decode(codec.encode(values, saturate=True)) == {
        "SpindleSpeedLeft": 5000.0,
        "BrakeTorqueLeft": -10000.0,
        "FastCounterLeft": 3,
    }
    with pytest.raises(EncodeError, match="expected a value for FastCounterLeft"):
        codec.encode({"SpindleSpeedLeft": 0.0, "BrakeTorqueLeft": 0.0})


def test_a_dbc_the_fast_path_does_not_implement_is_refused():
    db = cantools.database.load_string(
        'VERSION ""\nBU_: A\nBO_ 1 M: 2 A\n SG_ S : 7|16@0+ (1,0) [0|65535] "" A\n',
        database_format="dbc",
    )
    with pytest.raises(ValueError, match="little-endian"):
        FrameCodec(db.messages[0])
