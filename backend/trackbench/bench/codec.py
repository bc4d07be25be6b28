"""Frames to bytes and back at the speed a 1 kHz loop needs: layouts compiled once from the DBC.

cantools packs every frame through bitstruct and checks it signal by signal: measured here
12.6 µs to encode and 4.6 µs to decode one MEAS_FAST frame, while a period carries 4.6 frames
on average (the DBC's 4 627 frames/s), so cantools alone would take more than the period. The
layouts below are read from the same cantools database — start bit, length, sign, scale, offset
and range of every signal — and nothing is written by hand; tests/bench/test_codec.py checks
every frame against cantools. The arithmetic is cantools' own: raw = round((value − offset) /
scale), value = raw·scale + offset with the conversion's own scale and offset objects (so an
integer signal decodes to an int, as with cantools).

`quantise` is `decode(encode(values))` without building the bytes: the in-process bench link
(the dry run) passes each frame's values through it, so that it sees exactly what the DBC's
scaling lets through a CAN bus.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from cantools.database.can import Message, Signal

from trackbench.bench.errors import OutOfRangeError

Values = dict[str, float]


class EncodeError(ValueError):
    """A value a frame cannot carry (names the frame and the signal, says the range)."""


@dataclass(frozen=True, slots=True)
class SignalLayout:
    """Where a signal sits in its frame's payload (little-endian bit numbering), its scaling."""

    name: str
    start: int
    length: int
    signed: bool
    scale: float
    offset: float
    minimum: float
    maximum: float

    @property
    def mask(self) -> int:
        return (1 << self.length) - 1

    @property
    def tolerance(self) -> float:
        """cantools accepts a value this far outside the range (a rounding allowance)."""
        return abs(self.scale) * 1e-6


class FrameCodec:
    """One DBC message: `encode` values to bytes, `decode` bytes to values, `quantise` both."""

    __slots__ = ("_reading", "_scaling", "frame_id", "length", "name", "signals")

    def __init__(self, message: Message) -> None:
        self.name = message.name
        self.frame_id = message.frame_id
        self.length = message.length
        self.signals = tuple(_layout(message, signal) for signal in message.signals)
        # per signal what each direction needs, flat: this runs for every frame of every period
        # (measured alternately in one process against reading the layouts' attributes: a
        # MEAS_FAST frame's encode 3.7 → 2.2 µs, its decode 3.2 → 2.0 µs)
        self._scaling = tuple(
            (s.name, s.offset, s.scale, s.minimum, s.maximum, s.tolerance, s.start, s.mask)
            for s in self.signals
        )
        self._reading = tuple(
            (
                s.name,
                s.start,
                s.mask,
                1 << (s.length - 1) if s.signed else 0,  # the sign bit: raw − 2^length if set
                1 << s.length,
                s.scale,
                s.offset,
                s.minimum,
                s.maximum,
            )
            for s in self.signals
        )

    def encode(self, values: Mapping[str, float], saturate: bool = False) -> bytes:
        """The payload carrying `values` (every signal of the frame, physical units):
        raw = round((value − offset) / scale) per signal, after the range check or clip.

        Out of range raises EncodeError, unless `saturate`: then values are clipped to the
        range, as a sensor's output saturates at its full scale.
        """
        packed = 0
        try:
            for name, offset, scale, low, high, tolerance, start, mask in self._scaling:
                value = values[name]
                if saturate:
                    value = low if value < low else (high if value > high else value)
                elif not low - tolerance <= value <= high + tolerance:
                    self._refuse(name, value)
                packed |= (round((value - offset) / scale) & mask) << start
        except KeyError as exc:
            raise EncodeError(f"{self.name}: expected a value for {exc.args[0]}") from None
        return packed.to_bytes(self.length, "little")

    def decode(self, data: bytes) -> Values:
        """The physical values in `data`; OutOfRangeError when one is outside its DBC range."""
        packed = int.from_bytes(data, "little")
        values: Values = {}
        for name, start, mask, sign, span, scale, offset, low, high in self._reading:
            raw = (packed >> start) & mask
            if raw & sign:
                raw -= span
            value = raw * scale + offset
            if value < low or value > high:
                raise OutOfRangeError(
                    f"{self.name}.{name}: expected a value in [{low}, {high}], got {value}"
                )
            values[name] = value
        return values

    def quantise(self, values: Mapping[str, float], saturate: bool = False) -> Values:
        """decode(encode(values)), computed without the bytes (the ranges fit the bit widths).

        The loop of `encode` written out again: this runs for every frame of a dry run, and a
        call per signal would double its cost."""
        out: Values = {}
        try:
            for name, offset, scale, low, high, tolerance, _, _ in self._scaling:
                value = values[name]
                if saturate:
                    value = low if value < low else (high if value > high else value)
                elif not low - tolerance <= value <= high + tolerance:
                    self._refuse(name, value)
                out[name] = round((value - offset) / scale) * scale + offset
        except KeyError as exc:
            raise EncodeError(f"{self.name}: expected a value for {exc.args[0]}") from None
        return out

    def _refuse(self, name: str, value: float) -> None:
        s = next(s for s in self.signals if s.name == name)
        raise EncodeError(
            f"{self.name}.{name}: expected a value in [{s.minimum}, {s.maximum}], got {value}"
        )


def _layout(message: Message, signal: Signal) -> SignalLayout:
    """The layout of one cantools signal; refuses what the fast path does not implement."""
    where = f"{message.name}.{signal.name}"
    if signal.byte_order != "little_endian" or signal.is_float or signal.is_multiplexer:
        raise ValueError(f"{where}: only little-endian integer signals are supported")
    if signal.minimum is None or signal.maximum is None:
        raise ValueError(f"{where}: the DBC must give the signal's range")
    conversion = signal.conversion
    low_raw = -(1 << (signal.length - 1)) if signal.is_signed else 0
    high_raw = (1 << (signal.length - 1)) - 1 if signal.is_signed else (1 << signal.length) - 1
    ends = sorted(raw * conversion.scale + conversion.offset for raw in (low_raw, high_raw))
    if signal.minimum < ends[0] or signal.maximum > ends[1]:
        raise ValueError(f"{where}: its range does not fit its {signal.length} bits")
    return SignalLayout(
        signal.name,
        signal.start,
        signal.length,
        signal.is_signed,
        conversion.scale,
        conversion.offset,
        signal.minimum,
        signal.maximum,
    )
