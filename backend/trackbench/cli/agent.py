"""`trackbench agent --service URL [--bus B] [--axle A] [--spool-dir D] [--service-timeout S]`:
a bench agent (issue 17) on the PC wired to the bench, serving it to the service at URL.

The token (role `bench`, made by an admin: `POST /api/v1/tokens {"name": "<the bench's
name>", "role": "bench"}`) comes from TRACKBENCH_AGENT_TOKEN, never from the command line, where
every user of the PC could read it. Without `--bus` the agent starts an embedded twin, as `serve`
does. SIGTERM or Ctrl-C stops it: a run still going is stopped safely first.
"""

from __future__ import annotations

import argparse
import logging
import os
import secrets
import signal
import threading
from contextlib import ExitStack
from urllib.parse import urlsplit, urlunsplit

from trackbench.bench.bus import HUB_SECRET_ENV, BusConfig
from trackbench.bench.embedded import embedded_twin
from trackbench.bench.errors import BenchError
from trackbench.cli.errors import UsageError
from trackbench.service.agent import Agent, AgentSettings

TOKEN_ENV = "TRACKBENCH_AGENT_TOKEN"
LINK_PATH = "/api/v1/agents/link"


def link_url(service: str) -> str:
    """The agent link's WebSocket URL from the service's http(s) URL."""
    parts = urlsplit(service)
    scheme = {"http": "ws", "https": "wss"}.get(parts.scheme)
    if scheme is None or not parts.netloc:
        raise UsageError(f"--service: an http:// or https:// URL with a host, not {service!r}")
    return urlunsplit((scheme, parts.netloc, LINK_PATH, "", ""))


def run_agent(args: argparse.Namespace) -> int:
    token = os.environ.get(TOKEN_ENV, "")
    if not token:
        raise UsageError(f"{TOKEN_ENV}: set it to the bench's token (role bench)")
    if not 0.05 <= args.service_timeout <= 60:
        raise UsageError("--service-timeout: between 0.05 and 60 s")
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    stop = threading.Event()
    for signum in (signal.SIGTERM, signal.SIGINT):
        signal.signal(signum, lambda *_: stop.set())
    with ExitStack() as stack:
        if args.bus:
            try:
                bus = BusConfig.parse(args.bus)
            except BenchError as exc:
                raise UsageError(f"--bus: {exc}") from None
        else:  # the twin's hub admits only the processes that inherit this secret
            os.environ.setdefault(HUB_SECRET_ENV, secrets.token_hex(16))
            bus = stack.enter_context(embedded_twin(args.axle))
        settings = AgentSettings(
            link_url(args.service),
            token,
            bus,
            args.axle,
            twin=not args.bus,
            spool_dir=args.spool_dir,
            service_timeout_s=args.service_timeout,
        )
        print(f"agent of {bus.describe()} for {settings.service_url}", flush=True)
        Agent(settings).serve(stop)
    return 0
