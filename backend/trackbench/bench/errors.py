"""One exception hierarchy for the bench link, in the manner of python-can's CanError."""

from __future__ import annotations


class BenchError(Exception):
    """Anything that goes wrong between the worker and the bench."""


class BusConfigError(BenchError, ValueError):
    """A bus configuration that names no usable interface or has a bad value (names the key)."""


class ProtocolError(BenchError):
    """A received frame that the protocol cannot accept; counted, never fatal."""

    kind = "protocol"


class UnknownFrameError(ProtocolError):
    """A frame id that is not in the DBC."""

    kind = "unknown_id"


class WrongLengthError(ProtocolError):
    """A known frame id with a DLC other than the DBC's."""

    kind = "wrong_dlc"


class OutOfRangeError(ProtocolError):
    """A decoded value outside its signal's [min, max] in the DBC."""

    kind = "out_of_range"
