"""The CAN protocol between worker and bench: `protocol.dbc` read by cantools, nothing hard-coded.

Every frame, signal, scaling, range and cycle time lives in the DBC; this module only turns
python-can messages into named signal values and back, checks what arrives, and computes the bus
load the DBC implies.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from importlib import resources
from typing import NamedTuple

import can
import cantools
from cantools.database.can import Database, Message

from trackbench.bench.codec import FrameCodec
from trackbench.bench.errors import UnknownFrameError, WrongLengthError

DBC_FILE = "protocol.dbc"
CLASSIC_CAN_BITRATE = 1_000_000  # the bench's bus: classic CAN at 1 Mbit/s


def frame_bits(data_bytes: int, extended_id: bool = False) -> int:
    """Worst-case length of a classic CAN data frame on the wire, bit stuffing included.

    Standard id: 8n + 44 + ⌊(34 + 8n − 1)/4⌋; extended id: 8n + 64 + ⌊(54 + 8n − 1)/4⌋
    (Davis, Burns, Bril, Lukkien, "Controller Area Network schedulability analysis", 2007),
    interframe space included.
    """
    if extended_id:
        return 8 * data_bytes + 64 + (54 + 8 * data_bytes - 1) // 4
    return 8 * data_bytes + 44 + (34 + 8 * data_bytes - 1) // 4


class Decoded(NamedTuple):
    """A received frame: its DBC name and physical signal values (a tuple: made every frame)."""

    name: str
    signals: dict[str, float]
    timestamp: float


class Protocol:
    """The bench protocol, loaded once from the DBC; frames go through compiled codecs."""

    def __init__(self, database: Database | None = None) -> None:
        if database is None:
            text = resources.files("trackbench.bench").joinpath(DBC_FILE).read_text("utf-8")
            loaded = cantools.database.load_string(text, database_format="dbc")
            assert isinstance(loaded, Database)
            database = loaded
        self.database = database
        self._by_id: dict[int, Message] = {m.frame_id: m for m in database.messages}
        self._by_name: dict[str, Message] = {m.name: m for m in database.messages}
        self._codecs = {m.name: FrameCodec(m) for m in database.messages}
        self._codec_by_id = {c.frame_id: c for c in self._codecs.values()}

    def codec(self, name: str) -> FrameCodec:
        """Frame `name`'s compiled codec."""
        return self._codecs[name]

    def message(self, name: str) -> Message:
        """The DBC message definition `name`."""
        return self._by_name[name]

    def frame_id(self, name: str) -> int:
        return self._by_name[name].frame_id

    def encode(self, name: str, values: Mapping[str, float], saturate: bool = False) -> can.Message:
        """A python-can message for frame `name`.

        Values outside the DBC's ranges raise EncodeError, unless `saturate`: then they are
        clipped to the range, as a sensor's output saturates at its full scale.
        """
        codec = self._codecs[name]
        return can.Message(
            arbitration_id=codec.frame_id,
            data=codec.encode(values, saturate),
            is_extended_id=False,
        )

    def quantise(self, name: str, values: Mapping[str, float], saturate: bool = False) -> Decoded:
        """Frame `name` as its receiver decodes it, without the bytes (the in-process link)."""
        return Decoded(name, self._codecs[name].quantise(values, saturate), 0.0)

    def alive_counter(self, name: str) -> tuple[str, int] | None:
        """(signal, modulus) of frame `name`'s alive counter, the signal named *Counter*/*Alive*."""
        for signal in self._by_name[name].signals:
            if "Counter" in signal.name or "Alive" in signal.name:
                return signal.name, 1 << signal.length
        return None

    def decode(self, msg: can.Message) -> Decoded:
        """Named physical values of a received frame; raises a ProtocolError subclass if bad."""
        return self.decode_frame(
            msg.arbitration_id, bytes(msg.data), msg.timestamp, msg.is_extended_id
        )

    def decode_frame(
        self, frame_id: int, data: bytes, timestamp: float, extended_id: bool = False
    ) -> Decoded:
        """`decode` of a frame's id and bytes (a hub's local node has no python-can message)."""
        codec = self._codec_by_id.get(frame_id)
        if codec is None or extended_id:
            raise UnknownFrameError(f"unknown frame id 0x{frame_id:X}")
        if len(data) != codec.length:
            raise WrongLengthError(f"{codec.name}: expected DLC {codec.length}, got {len(data)}")
        return Decoded(codec.name, codec.decode(data), timestamp)

    def lockstep_answers(self) -> tuple[str, ...]:
        """The frames a lockstep twin sends in answer to each MOTOR_CMD, their counters
        repeating its counter: the bench's frames of the shortest cycle (TWIN_CLOCK's comment)."""
        sent = [m.name for m in self.database.messages if m.senders == ["BENCH"]]
        fastest = min(self.cycle_time_s(name) for name in sent)
        return tuple(name for name in sent if self.cycle_time_s(name) == fastest)

    def length(self, name: str) -> int:
        """Frame `name`'s data bytes (DLC)."""
        return self._codecs[name].length

    def bus_load(self, bitrate: int = CLASSIC_CAN_BITRATE) -> float:
        """Fraction of the bus the cyclic frames take, worst-case stuffing: Σ bits/cycle / rate."""
        bits_per_s = sum(
            frame_bits(m.length, m.is_extended_frame) * 1000.0 / m.cycle_time
            for m in self.database.messages
            if m.cycle_time
        )
        return bits_per_s / bitrate

    def cycle_time_s(self, name: str) -> float:
        """The DBC's cycle time of `name` in seconds (math.inf for event-only frames)."""
        ms = self._by_name[name].cycle_time
        return ms / 1000.0 if ms else math.inf
