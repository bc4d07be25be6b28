"""A sub-command imported when it runs, not when the parser is built.

Every `trackbench` process builds the whole parser, and so does every process the service spawns:
a spawned worker re-imports the console script, `trackbench.cli` with it. With every command's
body imported, that was the API, the store, the agent and scipy's signal and stats for a twin or
a worker that needs none of them (`python -X importtime -c "import trackbench.cli"`: 2.3 s on a
quiet host against 0.7 s for `trackbench.worker.run`). The `*_args` modules hold only the
arguments; the bodies they name are imported here, at the command's start.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable

Command = Callable[[argparse.Namespace], int]


def lazy(module: str, name: str) -> Command:
    """The function `name` of `module`, imported at its call."""

    def command(args: argparse.Namespace) -> int:
        function: Command = getattr(importlib.import_module(module), name)
        return function(args)

    return command
