"""Every sample of the loop into a preallocated buffer, handed on in chunks.

Two buffers of `chunk_samples` rows alternate: the loop writes one while the consumer (a queue to
the parent process, later the store) takes the other, so recording allocates nothing per period.
The sink gets a view of the buffer: it must copy or serialise it before the next chunk is full.

A paced run also hands on a chunk once its first sample is `max_age_s` old: the live view and the
service's hang watch then get a chunk at least that often on the wall clock, however slowly a
loaded host steps a lockstep run (`make bench` lab: four lockstep benches on two cores took over
0.5 s for 40 periods, and a run was called hung). The samples are the same either way; only
where the chunks end differs, which neither the store nor the run's hashes see.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from trackbench.contracts.channels import CHANNELS, Chunk, Sample


class Recorder:
    """`record(row)` each period; full chunks go to `sink`; `flush()` sends the partial last one."""

    def __init__(
        self,
        sink: Callable[[Chunk], None],
        chunk_samples: int = 1000,
        max_age_s: float | None = None,
    ) -> None:
        self._buffers = [np.empty((chunk_samples, len(CHANNELS))) for _ in range(2)]
        self._active = 0
        self._row = 0
        self._sink = sink
        self._max_age_s = max_age_s
        self._first_at = 0.0  # time.monotonic() of the current chunk's first sample
        self.samples = 0

    def record(self, row: Sample) -> None:
        buffer = self._buffers[self._active]
        buffer[self._row] = row
        self._row += 1
        self.samples += 1
        if self._max_age_s is None:
            if self._row == buffer.shape[0]:
                self._hand_on()
            return
        now = time.monotonic()
        if self._row == 1:
            self._first_at = now
        if self._row == buffer.shape[0] or now - self._first_at >= self._max_age_s:
            self._hand_on()

    def flush(self) -> None:
        if self._row:
            self._hand_on()

    def _hand_on(self) -> None:
        self._sink(self._buffers[self._active][: self._row])
        self._active ^= 1
        self._row = 0
