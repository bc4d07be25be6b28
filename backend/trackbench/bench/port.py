"""A node's end of the bench link: named frames out, decoded frames in, over CAN or in-process.

`CanPort` puts frames on a python-can bus (encoded with the DBC) and decodes what arrives; it
counts the bits both ways (the measured bus load) and the frames the protocol rejects, by kind,
without raising. `SendPort` only sends, over a socketcand connection left in its BCM mode, which
receives nothing: a line that can stay open at no cost (the service's e-stop). `wire()` joins
two nodes in one process: each frame's values pass through the DBC's scaling
(`Protocol.quantise`, bit for bit what a bus would carry) and reach the other end at once, with
no bytes, threads or clock. The dry run is the worker and the twin on a wire.
"""

from __future__ import annotations

import collections
import socket
import time
from collections.abc import Callable, Mapping
from typing import Protocol as Interface

import can

from trackbench.bench.errors import BenchError, ProtocolError
from trackbench.bench.protocol import Decoded, Protocol, frame_bits

CONNECT_S = 2.0  # a socketcand server on this machine answers at once


class Port(Interface):
    """Where a node sends and receives the bench protocol's frames."""

    protocol: Protocol
    rejected: collections.Counter[str]

    def send(self, name: str, values: Mapping[str, float], saturate: bool = False) -> None:
        """Frame `name` with `values` (physical units); BenchError if the link refuses it."""
        ...

    def recv(self, timeout_s: float = 0.0) -> Decoded | None:
        """The next accepted frame, waiting up to `timeout_s`; None if none came."""
        ...

    def traffic(self) -> tuple[int, int]:
        """(frames, bits on the wire) sent and received so far."""
        ...


class CanPort:
    """A python-can bus speaking the DBC."""

    def __init__(self, bus: can.BusABC, protocol: Protocol | None = None) -> None:
        self.bus = bus
        self.protocol = protocol or Protocol()
        self.rejected: collections.Counter[str] = collections.Counter()
        self.frames = 0
        self.bits = 0

    def send(self, name: str, values: Mapping[str, float], saturate: bool = False) -> None:
        msg = self.protocol.encode(name, values, saturate)
        try:
            self.bus.send(msg)
        except (can.CanError, OSError) as exc:
            raise BenchError(f"the bus refused {name}: {exc}") from exc
        self._count(msg)

    def recv(self, timeout_s: float = 0.0) -> Decoded | None:
        end = time.perf_counter() + timeout_s
        while True:
            try:
                msg = self.bus.recv(max(end - time.perf_counter(), 0.0))
            except (can.CanError, OSError) as exc:
                raise BenchError(f"the bus failed: {exc}") from exc
            if msg is None:
                return None
            self._count(msg)
            try:
                return self.protocol.decode(msg)
            except ProtocolError as exc:
                self.rejected[exc.kind] += 1

    def traffic(self) -> tuple[int, int]:
        return self.frames, self.bits

    def _count(self, msg: can.Message) -> None:
        self.frames += 1
        self.bits += frame_bits(msg.dlc, msg.is_extended_id)


class SendPort:
    """Frames out through a socketcand server in BCM mode (`< send id len bytes >`): nothing
    comes back, so nothing has to be read to keep the connection alive."""

    def __init__(self, host: str, port: int, channel: str, protocol: Protocol | None = None):
        self.protocol = protocol or Protocol()
        self.rejected: collections.Counter[str] = collections.Counter()
        self.frames = self.bits = 0
        try:
            self._socket = socket.create_connection((host, port), timeout=CONNECT_S)
            self._socket.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._expect(b"< hi >")
            self._socket.sendall(f"< open {channel} >".encode("ascii"))
            self._expect(b"< ok >")
        except OSError as exc:
            raise BenchError(f"no socketcand server at {host}:{port} ({exc})") from exc

    def _expect(self, reply: bytes) -> None:
        got = self._socket.recv(len(reply))
        if got != reply:
            raise OSError(f"expected {reply!r}, got {got!r}")

    def send(self, name: str, values: Mapping[str, float], saturate: bool = False) -> None:
        msg = self.protocol.encode(name, values, saturate)
        data = " ".join(f"{b:02x}" for b in msg.data)
        line = f"< send {msg.arbitration_id:03X} {msg.dlc:X} {data} >"
        try:
            self._socket.sendall(line.encode("ascii"))
        except OSError as exc:
            raise BenchError(f"the bus refused {name}: {exc}") from exc
        self.frames += 1
        self.bits += frame_bits(msg.dlc)

    def recv(self, timeout_s: float = 0.0) -> Decoded | None:
        return None

    def traffic(self) -> tuple[int, int]:
        return self.frames, self.bits

    def close(self) -> None:
        self._socket.close()


class WireEnd:
    """One end of an in-process wire: what the other end sends is taken here, or handed at
    once to the handler given to `listen` (the twin steps inside the worker's send)."""

    def __init__(self, protocol: Protocol) -> None:
        self.protocol = protocol
        self.rejected: collections.Counter[str] = collections.Counter()
        self.peer: WireEnd | None = None
        self.frames = 0
        self.bits = 0
        self._inbox: collections.deque[Decoded] = collections.deque()
        self._handler: Callable[[Decoded], None] | None = None
        names = [m.name for m in protocol.database.messages]
        self._quantise = {name: protocol.codec(name).quantise for name in names}
        self._bits = {name: frame_bits(protocol.length(name)) for name in names}

    def listen(self, handler: Callable[[Decoded], None]) -> None:
        self._handler = handler

    def send(self, name: str, values: Mapping[str, float], saturate: bool = False) -> None:
        peer = self.peer
        assert peer is not None
        bits = self._bits[name]
        self.frames += 1
        self.bits += bits
        peer.frames += 1
        peer.bits += bits
        peer.deliver(Decoded(name, self._quantise[name](values, saturate), 0.0))

    def deliver(self, frame: Decoded) -> None:
        if self._handler is not None:
            self._handler(frame)
        else:
            self._inbox.append(frame)

    def recv(self, timeout_s: float = 0.0) -> Decoded | None:
        """Nothing arrives later on a wire: an empty inbox is None at once."""
        return self._inbox.popleft() if self._inbox else None

    def traffic(self) -> tuple[int, int]:
        return self.frames, self.bits


def wire(protocol: Protocol | None = None) -> tuple[WireEnd, WireEnd]:
    """Two joined ends (worker's, bench's) sharing one protocol."""
    protocol = protocol or Protocol()
    a, b = WireEnd(protocol), WireEnd(protocol)
    a.peer, b.peer = b, a
    return a, b
