"""Samples: bit-exact through encode/decode and the database; time windows cut at samples."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from tests.store.conftest import chunk, new_run
from trackbench.contracts.channels import CHANNELS, COLUMN
from trackbench.store.models import ChunkRow, Run
from trackbench.store.queries import append_chunk
from trackbench.store.samples import (
    chunk_samples,
    count_samples,
    decode,
    encode,
    iter_samples,
    read_rows,
    read_samples,
)

SPECIAL = np.array([np.nan, -np.nan, np.inf, -np.inf, 0.0, -0.0, 5e-324, np.finfo(float).max])


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint64)


@settings(max_examples=200, deadline=None)
@given(
    arrays(
        np.uint64,
        st.tuples(st.integers(1, 60), st.integers(1, 30)),
        elements=st.one_of(
            st.integers(0, 2**64 - 1),  # any bit pattern: NaN payloads, subnormals, signs
            st.sampled_from(_bits(SPECIAL).tolist()),
        ),
    )
)
def test_encode_decode_is_bit_exact(bits):
    rows = bits.view(np.float64)
    back = decode(encode(rows), *rows.shape)
    assert back.shape == rows.shape
    assert np.array_equal(_bits(back), bits)


def test_a_chunk_is_read_by_its_channel_names_not_their_places():
    """A chunk written by another channel table (reordered, one channel fewer, one the table
    no longer has) reads back under today's names; one without names is refused."""
    written = ["radius_m", "t_s", "retired_channel", *CHANNELS[2:8]]
    rows = np.arange(3.0 * len(written)).reshape(3, len(written))
    old = ChunkRow(
        run_id=1,
        seq=0,
        samples=3,
        channels=len(written),
        channel_names=",".join(written),
        data=encode(rows),
    )
    back = chunk_samples(old)
    assert back.shape == (3, len(CHANNELS))
    for name in CHANNELS:
        column = back[:, COLUMN[name]]
        if name in written:
            assert np.array_equal(column, rows[:, written.index(name)]), name
        else:
            assert np.isnan(column).all(), name
    with pytest.raises(ValueError, match="without names"):
        chunk_samples(replace_names(old, None))


def replace_names(chunk: ChunkRow, names: str | None) -> ChunkRow:
    return ChunkRow(
        run_id=chunk.run_id,
        seq=chunk.seq,
        samples=chunk.samples,
        channels=chunk.channels,
        channel_names=names,
        data=chunk.data,
    )


def test_samples_with_nan_and_inf_come_back_bit_exact_from_the_file(store, bench_ids):
    run_id = new_run(store, bench_ids[0])
    first, second = chunk(0.0, seed=1), chunk(1.0, seed=2)
    first[:8, 5] = SPECIAL
    second[:, 6:9] = np.nan  # model channels outside a stop
    with store.session() as session:
        append_chunk(session, run_id, 0, first)
        append_chunk(session, run_id, 1, second)
    with store.session() as session:
        data = read_samples(session, run_id)
    assert np.array_equal(_bits(data), _bits(np.concatenate([first, second])))


def test_read_samples_cuts_time_windows_at_samples(store, bench_ids):
    run_id = new_run(store, bench_ids[0])
    chunks = [chunk(float(k), seed=k) for k in range(3)]  # t = 0.00 … 2.99 in 0.01 s steps
    with store.session() as session:
        for seq, rows in enumerate(chunks):
            append_chunk(session, run_id, seq, rows)
    everything = np.concatenate(chunks)
    t = everything[:, 0]
    with store.session() as session:
        assert np.array_equal(read_samples(session, run_id), everything)
        for t0, t1 in ((0.5, 1.5), (1.0, 1.0), (None, 0.3), (2.5, None), (0.995, 0.999)):
            keep = np.ones(len(t), dtype=bool)
            if t0 is not None:
                keep &= t >= t0
            if t1 is not None:
                keep &= t <= t1
            window = read_samples(session, run_id, t0, t1)
            assert np.array_equal(window, everything[keep]), (t0, t1)
            assert count_samples(session, run_id, t0, t1) == keep.sum(), (t0, t1)
            blocks = list(iter_samples(session, run_id, t0, t1))
            assert np.array_equal(np.concatenate([everything[:0], *blocks]), window), (t0, t1)
        assert len(read_samples(session, run_id, 0.5, 1.5)) == 101
        assert read_samples(session, run_id, 5.0, 6.0).shape == (0, len(CHANNELS))
        assert read_samples(session, run_id + 1).shape == (0, len(CHANNELS))


def test_append_chunk_counts_the_samples_on_the_run(store, bench_ids):
    run_id = new_run(store, bench_ids[0])
    with store.session() as session:
        run = session.get(Run, run_id)
        append_chunk(session, run_id, 0, chunk(0.0, samples=1000))
        append_chunk(session, run_id, 1, chunk(10.0, samples=250))
        assert run.samples == 1250  # the loaded object follows the UPDATE
    with store.session() as session:
        assert session.get(Run, run_id).samples == 1250


def test_rows_by_their_place_in_the_record_come_from_the_chunks_that_hold_them(store, bench_ids):
    """Chunks of 7, 5 and 9 samples: any slice reads back as the same slice of all of them."""
    rng = np.random.default_rng(1)
    blocks = [rng.normal(size=(n, len(CHANNELS))) for n in (7, 5, 9)]
    run_id = new_run(store, bench_ids[0])
    with store.session() as s:
        for seq, block in enumerate(blocks):
            append_chunk(s, run_id, seq, block)
    everything = np.concatenate(blocks)
    with store.session() as s:
        for first, last in ((0, 21), (3, 9), (7, 12), (12, 21), (20, 21), (21, 30)):
            np.testing.assert_array_equal(read_rows(s, run_id, first, last), everything[first:last])
