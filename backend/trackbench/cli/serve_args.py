"""The arguments of `trackbench serve` (its body: cli/serve.py, imported when it runs)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from trackbench.cli.lazy import lazy


def add_subparser(commands: argparse._SubParsersAction[Any]) -> None:
    serve = commands.add_parser("serve", help="the REST API, dashboard and (by default) the twin")
    serve.add_argument("--host", help="bind address (default 127.0.0.1)")
    serve.add_argument("--port", type=int, help="port (default 8000)")
    serve.add_argument("--data-dir", type=Path, help="database and files (default ./data)")
    serve.add_argument("--bus", help="the bench's bus instead of the embedded twin")
    serve.add_argument(
        "--benches", type=int, help="embedded twins, one bench each (default 1; not with --bus)"
    )
    serve.add_argument("--certfile", type=Path, help="PEM certificate: serve HTTPS")
    serve.add_argument("--keyfile", type=Path, help="the certificate's PEM private key")
    serve.set_defaults(func=lazy("trackbench.cli.serve", "run_serve"), prog=serve.prog)
