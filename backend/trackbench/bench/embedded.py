"""The embedded bench: `trackbench twin` started as its own process on a free loopback port."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager

from trackbench.bench.bus import BusConfig
from trackbench.bench.errors import BenchError


@contextmanager
def embedded_twin(axle: str, *extra: str) -> Iterator[BusConfig]:
    """`trackbench twin` on a free loopback port for as long as the context lasts; `extra` are
    further arguments (fault injection for benchmarks)."""
    # stderr into a file: a pipe nobody reads during the run could fill and stall the twin
    with tempfile.TemporaryFile("w+") as errors:
        twin = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "trackbench",
                "twin",
                "--port",
                "0",
                "--axle",
                axle,
                "--exit-with-parent",
                *extra,
            ],
            stdout=subprocess.PIPE,
            stderr=errors,
            text=True,
        )
        try:
            assert twin.stdout is not None
            try:
                ready = json.loads(twin.stdout.readline())
            except json.JSONDecodeError:
                twin.wait(10)
                errors.seek(0)
                raise BenchError(f"the twin did not start: {errors.read()[-500:]}") from None
            yield BusConfig.parse(ready["bus"])
        finally:
            twin.terminate()
            try:
                twin.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                twin.kill()
                twin.communicate()
