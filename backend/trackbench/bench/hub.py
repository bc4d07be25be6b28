"""A CAN bus between OS processes on 127.0.0.1: a small hub speaking the socketcand protocol.

This machine has no kernel vcan and python-can's `virtual` bus stays inside one process, so the
default link between worker and twin is python-can's own `socketcand` client against this hub,
which the twin hosts in its own process (bench/twin_host.py: the twin is the hub's local node).
It was chosen on the numbers in ../shared/design/architecture.md (0.23 ms median round trip,
≈ 87 000 frames/s, against ≈ 25 000 for python-can-remote; the bench needs ≈ 4 000 frames/s) and
because a real bench reached over the network through socketcand is then the same client.

Like a bus, every frame one client sends reaches every other client in raw mode. A client that
stays in socketcand's BCM mode (no `rawmode`) may send but receives nothing: the service's
e-stop line, kept open so that pressing never waits for a connection. The hub listens on a
loopback address only; it refuses any other. With a secret (bus.HUB_SECRET_ENV, issue 15) a
client must first open "<channel>.<secret>": any other local process gets "< error unknown
channel >" and can neither send nor listen, so only the service's own processes drive the bench.
As in socketcand, nothing is sent or heard before a channel is open.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import ipaddress
import os
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol as Interface

from trackbench.bench.bus import hub_channel
from trackbench.bench.errors import BusConfigError
from trackbench.pacing import prefer_realtime

RAW_MODE_GRACE_S = 0.02  # python-can's client reads "< ok >" alone: no frame may share its segment
MAX_CLIENT_BACKLOG = 1 << 20  # bytes queued for one client before it is dropped (bus-off)
READ_BYTES = 1 << 16  # a read takes every command that has arrived
HUB_PRIORITY = 15  # SCHED_FIFO where allowed: the bus must not stall behind the nodes it serves


@dataclass
class HubStats:
    """What crossed the hub: frames and data bytes, for the measured bus load."""

    frames: int = 0
    data_bytes: int = 0
    clients: int = 0
    dropped_clients: int = 0
    started: float = field(default_factory=time.monotonic)


Frame = tuple[bytes, bytes]  # (the id as the sender wrote it in hex, the data)


class LocalNode(Interface):
    """A node on the bus in the hub's own process (bench/twin_host.py)."""

    def deliver(self, frames: list[Frame], stamp: float) -> None:
        """Frames another client sent, arrived at `stamp` (time.time())."""
        ...


def _check_loopback(host: str) -> None:
    try:
        loopback = ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = host == "localhost"
    if not loopback:
        raise BusConfigError(f"hub host: expected a loopback address (127.0.0.1), got {host!r}")


def _parse_send(line: bytes) -> Frame | None:
    """b'< send 110 6 f0 49 32 ee f0 3 >' → (b'110', data); None if malformed."""
    parts = line[1:-1].split()
    if len(parts) < 3 or parts[0] != b"send":
        return None
    try:
        length = int(parts[2], 16)
        data = bytes(int(b, 16) for b in parts[3 : 3 + length])
        int(parts[1], 16)
    except ValueError:
        return None
    if len(data) != length or length > 8:
        return None
    return parts[1], data


def _split(data: bytes) -> tuple[list[bytes], bytes]:
    """Complete `< … >` commands in `data`, and the incomplete rest to wait for."""
    *complete, rest = data.split(b">")
    commands = [piece[piece.find(b"<") :] + b">" for piece in complete if b"<" in piece]
    return commands, rest if b"<" in rest else b""


class _Client(asyncio.Protocol):
    """One connection: its commands in as they arrive, the other clients' frames out.

    A protocol's callbacks, not a stream reader's coroutine and an await per command: in
    lockstep at max pace the hub's CPU time a period fell from ≈ 280 to ≈ 190 µs (user time
    over 5000 periods, slow host), which a loaded machine gives to the loop instead.
    """

    def __init__(self, hub: Hub) -> None:
        self.hub = hub
        self.opened = self.raw = self._entering_raw = False
        self.transport: asyncio.Transport | None = None
        self._pending = b""

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        assert isinstance(transport, asyncio.Transport)
        self.transport = transport
        self.hub.join(self)
        transport.write(b"< hi >")

    def connection_lost(self, exc: Exception | None) -> None:
        self.hub.leave(self)

    def data_received(self, data: bytes) -> None:
        self._pending += data
        if not self._entering_raw:
            self._take_commands()

    def _take_commands(self) -> None:
        """The complete commands received; after `rawmode` the rest waits out the grace, so
        that nothing this client sends is answered before it can hear the answer."""
        commands, self._pending = _split(self._pending)
        frames = []
        for index, line in enumerate(commands):
            frame = self._command(line)
            if frame is not None:
                frames.append(frame)
            if self._entering_raw:
                self._pending = b"".join(commands[index + 1 :]) + self._pending
                break
        if frames:  # what one read brought goes out in one write per client
            self.hub.broadcast(self, frames)

    def write(self, data: bytes) -> None:
        assert self.transport is not None
        self.transport.write(data)

    def _command(self, line: bytes) -> Frame | None:
        """One command; a `send` on an open channel gives the frame to pass on."""
        words = line[1:-1].split()
        if not words:
            return None
        if words[0] != b"open" and not self.opened:
            self.write(b"< error open a channel first >")
        elif words[0] == b"send":  # raw mode, or socketcand's BCM mode: one frame out
            return _parse_send(line)
        elif words[0] == b"open":
            named = words[1] if len(words) == 2 else b""
            self.opened = self.hub.admits(named)
            self.write(b"< ok >" if self.opened else b"< error unknown channel >")
        elif words[0] == b"rawmode":
            self.write(b"< ok >")
            self._entering_raw = True
            asyncio.get_running_loop().call_later(RAW_MODE_GRACE_S, self._listen)
        else:
            self.write(b"< error unknown command >")
        return None

    def _listen(self) -> None:
        self.raw, self._entering_raw = True, False
        if self.transport is not None and not self.transport.is_closing():
            self._take_commands()


class Hub:
    """The socketcand-protocol hub of one channel. Start with `serve()` in an event loop."""

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 0,
        channel: str = "trackbench0",
        secret: str | None = None,
    ) -> None:
        _check_loopback(host)
        self.host, self.port, self.channel = host, port, channel
        self._expected = hub_channel(channel, secret).encode()
        self.stats = HubStats()
        self._clients: list[_Client] = []
        self._nodes: list[LocalNode] = []
        self._server: asyncio.Server | None = None

    async def serve(self) -> None:
        """Bind and accept clients until cancelled; `port` is the bound port afterwards."""
        loop = asyncio.get_running_loop()
        self._server = await loop.create_server(lambda: _Client(self), self.host, self.port)
        self.port = self._server.sockets[0].getsockname()[1]

    async def close(self) -> None:
        if self._server is not None:
            self._server.close()
        for client in list(self._clients):
            assert client.transport is not None
            client.transport.close()
        if self._server is not None:
            await self._server.wait_closed()
        await asyncio.sleep(0)  # let the closed connections report it

    def join(self, client: _Client) -> None:
        self._clients.append(client)
        self.stats.clients += 1

    def leave(self, client: _Client) -> None:
        if client in self._clients:
            self._clients.remove(client)

    def admits(self, channel: bytes) -> bool:
        """The channel named is this hub's (with its secret), compared without a timing hint."""
        return hmac.compare_digest(channel, self._expected)

    def attach(self, node: LocalNode) -> None:
        """A node in this process (the twin) on the bus: it hears every client, they hear it."""
        self._nodes.append(node)

    def broadcast(self, sender: object, frames: list[Frame]) -> None:
        """`frames` to every client in raw mode and every local node but the sender, stamped
        now; a client too far behind is dropped. The clients first: a node may answer at once
        (the twin in lockstep), and no client may hear the answer before the question."""
        stamp = time.time()
        self.stats.frames += len(frames)
        self.stats.data_bytes += sum(len(data) for _, data in frames)
        text = f"{stamp:.6f}".encode("ascii")
        lines = b"".join(
            b"< frame %s %s %s >" % (can_id, text, data.hex().upper().encode())
            for can_id, data in frames
        )
        for client in self._clients:
            if client is sender or not client.raw or client.transport is None:
                continue
            transport = client.transport
            if transport.get_write_buffer_size() > MAX_CLIENT_BACKLOG:
                self.stats.dropped_clients += 1
                client.raw = False
                transport.abort()
                continue
            transport.write(lines)
        for node in self._nodes:
            if node is not sender:
                node.deliver(frames, stamp)


class HubThread:
    """The hub on its own event loop in a daemon thread: `with HubThread() as hub: hub.port`."""

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 0,
        channel: str = "trackbench0",
        secret: str | None = None,
    ) -> None:
        self.hub = Hub(host, port, channel, secret)
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._run, name="can-hub", daemon=True)

    @property
    def port(self) -> int:
        return self.hub.port

    def start(self) -> HubThread:
        self._thread.start()
        if not self._ready.wait(5.0):
            raise BusConfigError("hub: could not start listening within 5 s")
        return self

    def stop(self) -> None:
        if not self._thread.is_alive():
            return
        asyncio.run_coroutine_threadsafe(self.hub.close(), self._loop).result(5.0)
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(5.0)

    def __enter__(self) -> HubThread:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _run(self) -> None:
        prefer_realtime(HUB_PRIORITY)
        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(self.hub.serve())
        self._ready.set()
        with contextlib.suppress(RuntimeError):
            self._loop.run_forever()
        self._loop.close()


def serve(
    host: str, port: int, channel: str, ready: Callable[[int], None], secret: str | None = None
) -> None:
    """Run the hub in this process's main thread until SIGTERM or SIGINT; `ready(port)` once bound
    (`trackbench hub`: a bus that every node joins with `--bus`; the twin hosts its own)."""
    prefer_realtime(HUB_PRIORITY)

    async def main() -> None:
        hub = Hub(host, port, channel, secret)
        await hub.serve()
        stop = asyncio.Event()
        loop = asyncio.get_running_loop()
        for signum in (signal.SIGTERM, signal.SIGINT):
            loop.add_signal_handler(signum, stop.set)
        ready(hub.port)
        parent = os.getppid()
        while not stop.is_set():  # a hub whose parent has died (even by SIGKILL) goes too
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), 1.0)
            if os.getppid() != parent:
                break
        await hub.close()

    asyncio.run(main())
