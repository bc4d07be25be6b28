"""Room kept on the data directory's disk for the end of runs, when the disk fills.

A run that cannot store its samples any more (a full disk) must still be ended cleanly: its
status, its cause and its events need a few pages of the database and its WAL. A file of
`RESERVE_BYTES` is kept beside the database and given up at that moment; it is made again at
the next start.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

RESERVE_BYTES = 8 << 20  # assumption: a few hundred pages of SQLite and its WAL, with room


class DiskReserve:
    def __init__(self, directory: Path) -> None:
        self.path = directory / "reserve.bin"

    def keep(self) -> bool:
        """Make the reserve (once); False if the disk has not even that much room."""
        if self.path.exists():
            return True
        try:
            with self.path.open("wb") as f:
                os.posix_fallocate(f.fileno(), 0, RESERVE_BYTES)
        except OSError:
            with contextlib.suppress(OSError):
                self.path.unlink()
            return False
        return True

    def release(self) -> bool:
        """Give the room back to the disk; False if there was none kept."""
        try:
            self.path.unlink()
        except FileNotFoundError:
            return False
        return True
