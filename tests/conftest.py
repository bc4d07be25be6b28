"""Shared test helpers: run the real console script as a user would."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

TRACKBENCH = Path(sys.executable).with_name("trackbench")


@pytest.fixture
def trackbench():
    """Run `trackbench ARGS` in a subprocess; returns the CompletedProcess (text mode)."""

    def run(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(TRACKBENCH), *args],
            check=False,
            input=stdin,
            capture_output=True,
            text=True,
            timeout=60,
        )

    return run
