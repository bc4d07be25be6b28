"""The CAN protocol between worker and bench: `protocol.dbc` read by cantools, nothing hard-coded.

Every frame, signal, scaling, range and cycle time lives in the DBC; this module only turns
python-can messages into named signal values and back, checks what arrives, and computes the bus
load the DBC implies.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from typing import Any

import can
import cantools
from cantools.database.can import Database, Message

from trackbench.bench.errors import OutOfRangeError, UnknownFrameError, WrongLengthError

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


@dataclass(frozen=True, slots=True)
class Decoded:
    """A received frame: its DBC name and physical signal values."""

    name: str
    signals: dict[str, float]
    timestamp: float


class Protocol:
    """The bench protocol, loaded once from the DBC."""

    def __init__(self, database: Database | None = None) -> None:
        if database is None:
            text = resources.files("trackbench.bench").joinpath(DBC_FILE).read_text("utf-8")
            loaded = cantools.database.load_string(text, database_format="dbc")
            assert isinstance(loaded, Database)
            database = loaded
        self.database = database
        self._by_id: dict[int, Message] = {m.frame_id: m for m in database.messages}
        self._by_name: dict[str, Message] = {m.name: m for m in database.messages}

    def message(self, name: str) -> Message:
        """The DBC message definition `name`."""
        return self._by_name[name]

    def frame_id(self, name: str) -> int:
        return self._by_name[name].frame_id

    def encode(self, name: str, values: Mapping[str, float], saturate: bool = False) -> can.Message:
        """A python-can message for frame `name`.

        Values outside the DBC's ranges raise, unless `saturate`: then they are clipped to the
        range, as a sensor's output saturates at its full scale.
        """
        m = self._by_name[name]
        data = dict(values)
        if saturate:
            for signal in m.signals:
                low, high = signal.minimum, signal.maximum
                if low is not None and high is not None and signal.name in data:
                    data[signal.name] = min(max(data[signal.name], low), high)
        payload = m.encode(data, scaling=True, strict=True)
        return can.Message(arbitration_id=m.frame_id, data=payload, is_extended_id=False)

    def alive_counter(self, name: str) -> tuple[str, int] | None:
        """(signal, modulus) of frame `name`'s alive counter, the signal named *Counter*/*Alive*."""
        for signal in self._by_name[name].signals:
            if "Counter" in signal.name or "Alive" in signal.name:
                return signal.name, 1 << signal.length
        return None

    def decode(self, msg: can.Message) -> Decoded:
        """Named physical values of a received frame; raises a ProtocolError subclass if bad."""
        m = self._by_id.get(msg.arbitration_id)
        if m is None or msg.is_extended_id != m.is_extended_frame:
            raise UnknownFrameError(f"unknown frame id 0x{msg.arbitration_id:X}")
        if msg.dlc != m.length:
            raise WrongLengthError(f"{m.name}: expected DLC {m.length}, got {msg.dlc}")
        values: dict[str, Any] = m.decode(bytes(msg.data), decode_choices=False, scaling=True)
        for signal in m.signals:
            value = values[signal.name]
            low, high = signal.minimum, signal.maximum
            if (low is not None and value < low) or (high is not None and value > high):
                raise OutOfRangeError(
                    f"{m.name}.{signal.name}: expected a value in [{low}, {high}], got {value}"
                )
        return Decoded(m.name, values, msg.timestamp)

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
