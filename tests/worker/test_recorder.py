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


def test_a_paced_runs_chunk_goes_once_it_is_old_however_few_samples_it_holds(monkeypatch):
    """A loaded host steps a lockstep run slowly: its chunks still go every `max_age_s` of wall
    time (the live view's frames, the service's hang watch), the samples unchanged."""
    clock = iter(0.011 * k for k in range(1000))  # 11 ms of wall time per period
    monkeypatch.setattr("trackbench.worker.recorder.time.monotonic", lambda: next(clock))
    chunks = []
    recorder = Recorder(lambda c: chunks.append(c.copy()), chunk_samples=40, max_age_s=0.04)
    for k in range(20):
        recorder.record((float(k),) * len(CHANNELS))
    recorder.flush()
    assert [len(c) for c in chunks] == [5, 5, 5, 5]  # 4 × 11 ms ≥ 40 ms: the 5th sample sends
    assert np.array_equal(np.concatenate(chunks)[:, 0], np.arange(20.0))
