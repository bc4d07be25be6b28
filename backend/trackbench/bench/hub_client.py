"""Our own two clients of a socketcand server (bench/hub.py): the e-stop line and the twin's end.

Every node that stands for the product (the worker, the service's monitor) speaks to the bus
through python-can, as it would to a real bench. Two ends do not:
- `SendPort` only sends, in socketcand's BCM mode, which receives nothing: a line that can stay
  open at no cost (the service's e-stop).
- `HubPort` is the twin's end of the hub it hosts, in raw mode. It holds the frames a period
  sends and writes them in one segment at `flush()`: the twin is the bench, and a bench's own
  frames reaching the bus is not what a run tests. Stop 1 of the paper plan in lockstep at max
  pace over CAN, four runs alternated with python-can's client (which writes each frame with a
  send and a setsockopt of its own): 1.97× real time against 1.77× (medians).
"""

from __future__ import annotations

import collections
import select
import socket
import time
from collections.abc import Mapping

import can

from trackbench.bench.errors import BenchError, ProtocolError
from trackbench.bench.protocol import Decoded, Protocol, frame_bits

CONNECT_S = 2.0  # a socketcand server on this machine answers at once
READ_BYTES = 1 << 16  # a read takes every frame that has arrived


def split_commands(data: bytes) -> tuple[list[bytes], bytes]:
    """Complete `< … >` commands in `data`, and the incomplete rest to wait for."""
    *complete, rest = data.split(b">")
    commands = [piece[piece.find(b"<") :] + b">" for piece in complete if b"<" in piece]
    return commands, rest if b"<" in rest else b""


def send_line(msg: can.Message) -> bytes:
    """A frame as socketcand's `< send id len bytes >`."""
    data = bytes(msg.data).hex(" ")
    return f"< send {msg.arbitration_id:03X} {msg.dlc:X} {data} >".encode("ascii")


def frame_message(line: bytes) -> can.Message | None:
    """`< frame 110 1734451234.123456 F04932EEF003 >` → its message; None for any other line."""
    parts = line[1:-1].split()
    if len(parts) != 4 or parts[0] != b"frame":
        return None
    try:
        return can.Message(
            arbitration_id=int(parts[1], 16),
            data=bytes.fromhex(parts[3].decode("ascii")),
            is_extended_id=len(parts[1]) != 3,
            timestamp=float(parts[2]),
            is_rx=True,
        )
    except ValueError:
        return None


def _connect(host: str, port: int, channel: str, raw: bool) -> socket.socket:
    """A socketcand session on `channel` (raw mode: it hears the bus), or BenchError."""
    try:
        sock = socket.create_connection((host, port), timeout=CONNECT_S)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        _expect(sock, b"< hi >")
        sock.sendall(f"< open {channel} >".encode("ascii"))
        _expect(sock, b"< ok >")
        if raw:
            sock.sendall(b"< rawmode >")
            _expect(sock, b"< ok >")
        sock.settimeout(None)
    except OSError as exc:
        raise BenchError(f"no socketcand server at {host}:{port} ({exc})") from exc
    return sock


def _expect(sock: socket.socket, reply: bytes) -> None:
    got = sock.recv(len(reply))
    if got != reply:
        raise OSError(f"expected {reply!r}, got {got!r}")


class SendPort:
    """Frames out through a socketcand server in BCM mode (`< send id len bytes >`): nothing
    comes back, so nothing has to be read to keep the connection alive."""

    def __init__(self, host: str, port: int, channel: str, protocol: Protocol | None = None):
        self.protocol = protocol or Protocol()
        self.rejected: collections.Counter[str] = collections.Counter()
        self.frames = self.bits = 0
        self._socket = _connect(host, port, channel, raw=False)

    def send(self, name: str, values: Mapping[str, float], saturate: bool = False) -> None:
        msg = self.protocol.encode(name, values, saturate)
        try:
            self._socket.sendall(send_line(msg))
        except OSError as exc:
            raise BenchError(f"the bus refused {name}: {exc}") from exc
        self.frames += 1
        self.bits += frame_bits(msg.dlc)

    def recv(self, timeout_s: float = 0.0) -> Decoded | None:
        return None

    def flush(self) -> None:
        """Each frame went at once."""

    def traffic(self) -> tuple[int, int]:
        return self.frames, self.bits

    def close(self) -> None:
        self._socket.close()


class HubPort:
    """The twin's end of its hub: frames held until `flush()`, the bus's frames decoded."""

    def __init__(self, host: str, port: int, channel: str, protocol: Protocol | None = None):
        self.protocol = protocol or Protocol()
        self.rejected: collections.Counter[str] = collections.Counter()
        self.frames = self.bits = 0
        self._socket = _connect(host, port, channel, raw=True)
        self._held: list[bytes] = []
        self._lines: collections.deque[bytes] = collections.deque()
        self._pending = b""

    def send(self, name: str, values: Mapping[str, float], saturate: bool = False) -> None:
        msg = self.protocol.encode(name, values, saturate)
        self._held.append(send_line(msg))
        self.frames += 1
        self.bits += frame_bits(msg.dlc)

    def flush(self) -> None:
        """The frames sent since the last flush, in one write."""
        if not self._held:
            return
        try:
            self._socket.sendall(b"".join(self._held))
        except OSError as exc:
            raise BenchError(f"the bus refused the bench's frames: {exc}") from exc
        finally:
            self._held.clear()

    def recv(self, timeout_s: float = 0.0) -> Decoded | None:
        end = time.perf_counter() + timeout_s
        while True:
            while self._lines:
                msg = frame_message(self._lines.popleft())
                if msg is None:
                    continue  # an answer to a command, not a frame
                self.frames += 1
                self.bits += frame_bits(msg.dlc, msg.is_extended_id)
                try:
                    return self.protocol.decode(msg)
                except ProtocolError as exc:
                    self.rejected[exc.kind] += 1
            if not self._read(max(end - time.perf_counter(), 0.0)):
                return None

    def _read(self, timeout_s: float) -> bool:
        """What has arrived within `timeout_s`, split into lines; False if nothing did."""
        try:
            ready, _, _ = select.select([self._socket], [], [], timeout_s)
            data = self._socket.recv(READ_BYTES) if ready else b""
        except OSError as exc:
            raise BenchError(f"the bus failed: {exc}") from exc
        if ready and not data:
            raise BenchError("the bus failed: the hub closed the connection")
        lines, self._pending = split_commands(self._pending + data)
        self._lines.extend(lines)
        return bool(data)

    def traffic(self) -> tuple[int, int]:
        return self.frames, self.bits

    def close(self) -> None:
        self._socket.close()
