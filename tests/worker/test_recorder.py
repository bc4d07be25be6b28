"""The recorder: preallocated, chunked, nothing lost at the end."""

from __future__ import annotations

import numpy as np

from trackbench.contracts.channels import CHANNELS
from trackbench.worker.recorder import Recorder


def test_samples_come_out_in_chunks_and_the_rest_on_flush():
    chunks = []
    recorder = Recorder(lambda c: chunks.append(c.copy()), chunk_samples=100)
    for k in range(250):
        recorder.record((float(k),) * len(CHANNELS))
    assert [len(c) for c in chunks] == [100, 100]
    recorder.flush()
    assert [len(c) for c in chunks] == [100, 100, 50]
    data = np.concatenate(chunks)
    assert np.array_equal(data[:, 0], np.arange(250.0))
    assert recorder.samples == 250
