"""One factory from configuration to a python-can bus: a real bench is a configuration change.

`BusConfig` names a python-can interface and its options (socketcan, pcan, kvaser, vector, slcan,
socketcand, …); `open_bus` opens it. The default is the twin's hub on 127.0.0.1 (hub.py). A
configuration is written `interface=pcan,channel=PCAN_USBBUS1,bitrate=1000000` on the command
line or as a JSON object in a file.
"""

from __future__ import annotations

import json
import logging
import math
import os
import socket
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can

from trackbench.bench.errors import BusConfigError
from trackbench.bench.protocol import CLASSIC_CAN_BITRATE

DEFAULT_HUB_PORT = 29536  # assumption: an unassigned port; socketcand's own default is 29536 too
DEFAULT_CHANNEL = "trackbench0"
# issue 15: the hub's shared secret, in the environment of the service and of the processes it
# starts (the twin, its hub, the workers); python-can's socketcand client can only name a
# channel, so a client proves it knows the secret by opening "<channel>.<secret>"
HUB_SECRET_ENV = "TRACKBENCH_HUB_SECRET"


def hub_secret() -> str | None:
    """This process's hub secret, None when the hub is open to every local client."""
    return os.environ.get(HUB_SECRET_ENV) or None


def hub_channel(channel: str, secret: str | None) -> str:
    """The channel name a client opens on a hub with `secret`."""
    return f"{channel}.{secret}" if secret else channel


@dataclass(frozen=True)
class BusConfig:
    """A python-can bus: the interface name, its channel, the bitrate and interface options."""

    interface: str = "socketcand"
    channel: str = DEFAULT_CHANNEL
    bitrate: int = CLASSIC_CAN_BITRATE
    options: dict[str, Any] = field(
        default_factory=lambda: {"host": "127.0.0.1", "port": DEFAULT_HUB_PORT}
    )

    def __post_init__(self) -> None:
        if self.interface not in can.VALID_INTERFACES:
            known = ", ".join(sorted(can.VALID_INTERFACES))
            raise BusConfigError(f"interface: expected one of {known}, got {self.interface!r}")
        if not (isinstance(self.bitrate, int) and 10_000 <= self.bitrate <= 1_000_000):
            raise BusConfigError(
                f"bitrate: expected a classic CAN bitrate in bit/s, got {self.bitrate!r}"
            )

    def opened_channel(self) -> str:
        """The channel name to open: on socketcand with our hub's secret, when this process
        has one (HUB_SECRET_ENV)."""
        if self.interface == "socketcand":
            return hub_channel(self.channel, hub_secret())
        return self.channel

    @classmethod
    def hub(cls, port: int, host: str = "127.0.0.1") -> BusConfig:
        """The twin's hub on this machine."""
        return cls(options={"host": host, "port": port})

    @classmethod
    def parse(cls, text: str) -> BusConfig:
        """From `key=value,key=value` or the path of a JSON file with the same keys."""
        path = Path(text)
        if text.endswith(".json") or path.is_file():
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError) as exc:
                raise BusConfigError(f"bus configuration {text!r}: {exc}") from None
            if not isinstance(data, dict):
                raise BusConfigError(f"bus configuration {text!r}: expected a JSON object")
        else:
            data = {}
            for item in filter(None, (part.strip() for part in text.split(","))):
                key, sep, value = item.partition("=")
                if not sep or not key:
                    raise BusConfigError(f"bus configuration: expected key=value, got {item!r}")
                data[key.strip()] = _scalar(value.strip())
        return cls.from_mapping(data)

    @classmethod
    def from_mapping(cls, data: dict[str, Any]) -> BusConfig:
        values = dict(data)
        known = {
            "interface": values.pop("interface", "socketcand"),
            "channel": str(values.pop("channel", DEFAULT_CHANNEL)),
            "bitrate": values.pop("bitrate", CLASSIC_CAN_BITRATE),
        }
        if known["interface"] == "socketcand":
            values.setdefault("host", "127.0.0.1")
            values.setdefault("port", DEFAULT_HUB_PORT)
        return cls(**known, options=values)

    def describe(self) -> str:
        extra = ",".join(f"{k}={v}" for k, v in sorted(self.options.items()))
        return f"interface={self.interface},channel={self.channel},bitrate={self.bitrate}" + (
            f",{extra}" if extra else ""
        )


def _scalar(text: str) -> Any:
    for convert in (int, float):
        try:
            value = convert(text)
        except ValueError:
            continue
        if isinstance(value, float) and not math.isfinite(value):
            break
        return value
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    return text


def _probe(host: str, port: int) -> None:
    """Fail at once if nothing listens: python-can's socketcand client would retry for 10 s."""
    try:
        with socket.create_connection((host, port), timeout=1.0) as probe:
            probe.recv(16)  # the server's "< hi >"; closing here is a client that went away
    except OSError as exc:
        raise BusConfigError(
            f"no socketcand server at {host}:{port} ({exc.strerror or exc})"
        ) from None


def open_bus(config: BusConfig) -> can.BusABC:
    """Open the configured bus; any failure becomes one BusConfigError naming the interface."""
    kwargs = dict(config.options)
    if config.interface == "socketcand":
        _probe(str(kwargs.get("host")), int(kwargs.get("port", DEFAULT_HUB_PORT)))
        kwargs.setdefault("tcp_tune", True)  # TCP_NODELAY: a 1 kHz loop cannot wait for Nagle
        # its client logs a warning for every frame split across two TCP reads, which is normal
        logging.getLogger("can.interfaces.socketcand.socketcand").setLevel(logging.ERROR)
    else:
        kwargs["bitrate"] = config.bitrate
    try:
        return can.Bus(interface=config.interface, channel=config.opened_channel(), **kwargs)
    except (can.CanError, OSError, ValueError, TypeError, ImportError) as exc:
        message = f"cannot open the {config.interface} bus ({config.describe()}): {exc}"
        raise BusConfigError(message) from exc
