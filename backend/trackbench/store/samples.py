"""Samples in chunks: all channels of consecutive samples in one BLOB, with their names.

A chunk records the channel names it was written with (issue 16), and is read back by name into
today's CHANNELS order: a channel table reordered or grown later cannot mislabel an old run (a
channel the chunk lacks reads NaN, one the table dropped is left out).

A chunk is stored channel-major (one contiguous little-endian float64 array per channel), raw:
full resolution, nothing rounded. Not compressed: zlib (level 1) saved only 28 % on recorder-like
data (noisy float64 mantissas do not compress) but decoding a 60 s run took 65 ms of the 100 ms
a plot query may take (`make bench`); raw, the run reads in ≈ 10 ms.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
from sqlalchemy import Select, select
from sqlalchemy.orm import Session

from trackbench.contracts.channels import CHANNELS
from trackbench.store.models import ChunkRow

CHUNKS_PER_FETCH = 64  # rows the driver fetches at a time when a run is streamed
RECORDED = ",".join(CHANNELS)  # a chunk's channel_names as the recorder writes them


def encode(rows: np.ndarray) -> bytes:
    """(samples × channels) float64 → bytes, channel-major."""
    return np.ascontiguousarray(rows.T, dtype="<f8").tobytes()


def decode(blob: bytes, samples: int, channels: int) -> np.ndarray:
    """bytes → (samples × channels) float64."""
    flat = np.frombuffer(blob, dtype="<f8")
    return flat.reshape(channels, samples).T


def chunk_row(run_id: int, seq: int, rows: np.ndarray) -> ChunkRow:
    return ChunkRow(
        run_id=run_id,
        seq=seq,
        t0_s=float(rows[0, 0]),
        t1_s=float(rows[-1, 0]),
        samples=rows.shape[0],
        channels=rows.shape[1],
        channel_names=RECORDED,
        data=encode(rows),
    )


def chunk_samples(chunk: ChunkRow) -> np.ndarray:
    """A stored chunk's samples, columns in CHANNELS order by the names it was written with."""
    rows = decode(chunk.data, chunk.samples, chunk.channels)
    if chunk.channel_names == RECORDED:
        return rows
    if chunk.channel_names is None:
        raise ValueError(
            f"chunk {chunk.seq} of run {chunk.run_id}: {chunk.channels} channels without names"
            " (written before migration 0004 by a different channel table): not readable"
        )
    written = {name: k for k, name in enumerate(chunk.channel_names.split(","))}
    out = np.full((chunk.samples, len(CHANNELS)), np.nan)
    for k, name in enumerate(CHANNELS):
        if name in written:
            out[:, k] = rows[:, written[name]]
    return out


def count_samples(
    session: Session, run_id: int, t0_s: float | None = None, t1_s: float | None = None
) -> int:
    """The samples `read_samples` would give: the chunks' own counts, decoding only the chunks
    the window's ends cut."""
    query = _chunks(run_id, t0_s, t1_s).with_only_columns(
        ChunkRow.seq, ChunkRow.t0_s, ChunkRow.t1_s, ChunkRow.samples
    )
    total, cut = 0, []
    for seq, first_s, last_s, samples in session.execute(query):
        inside = (t0_s is None or first_s >= t0_s) and (t1_s is None or last_s <= t1_s)
        if inside:
            total += samples
        else:
            cut.append(seq)
    for seq in cut:
        chunk = session.scalars(_chunks(run_id).where(ChunkRow.seq == seq)).one()
        total += len(_window(chunk_samples(chunk), t0_s, t1_s))
    return total


def iter_samples(
    session: Session, run_id: int, t0_s: float | None = None, t1_s: float | None = None
) -> Iterator[np.ndarray]:
    """`read_samples` one chunk at a time, in time order, in bounded memory (a streamed export
    or reduction holds one chunk and the database driver's buffer)."""
    query = _chunks(run_id, t0_s, t1_s).execution_options(yield_per=CHUNKS_PER_FETCH)
    for chunk in session.scalars(query):
        yield _window(chunk_samples(chunk), t0_s, t1_s)
        session.expunge(chunk)  # not kept in the session's identity map


def read_samples(
    session: Session, run_id: int, t0_s: float | None = None, t1_s: float | None = None
) -> np.ndarray:
    """Every stored sample of a run in time order (optionally only those in [t0, t1])."""
    return np.concatenate(
        [np.empty((0, len(CHANNELS))), *iter_samples(session, run_id, t0_s, t1_s)]
    )


def _chunks(run_id: int, t0_s: float | None = None, t1_s: float | None = None) -> Select[Any]:
    """The run's chunks overlapping [t0, t1] (every one without a window), in order."""
    query = select(ChunkRow).where(ChunkRow.run_id == run_id).order_by(ChunkRow.seq)
    if t0_s is not None:
        query = query.where(ChunkRow.t1_s >= t0_s)
    if t1_s is not None:
        query = query.where(ChunkRow.t0_s <= t1_s)
    return query


def _window(rows: np.ndarray, t0_s: float | None, t1_s: float | None) -> np.ndarray:
    """The rows whose time is within [t0, t1] (every row without a window)."""
    keep = np.ones(len(rows), dtype=bool)
    if t0_s is not None:
        keep &= rows[:, 0] >= t0_s
    if t1_s is not None:
        keep &= rows[:, 0] <= t1_s
    return rows if keep.all() else rows[keep]


def read_rows(session: Session, run_id: int, first: int, last: int) -> np.ndarray:
    """Samples [first, last) of a run by their place in the record, reading only the chunks
    that hold them (a stop's worth, whatever the run's length)."""
    sizes = session.execute(
        select(ChunkRow.seq, ChunkRow.samples)
        .where(ChunkRow.run_id == run_id)
        .order_by(ChunkRow.seq)
    ).all()
    wanted, offset, begin = [], 0, None
    for seq, samples in sizes:
        if offset + samples > first and offset < last:
            wanted.append(seq)
            begin = offset if begin is None else begin
        offset += samples
    if not wanted:
        return np.empty((0, len(CHANNELS)))
    query = (
        select(ChunkRow)
        .where(ChunkRow.run_id == run_id, ChunkRow.seq.in_(wanted))
        .order_by(ChunkRow.seq)
    )
    data = np.concatenate([chunk_samples(c) for c in session.scalars(query)])
    assert begin is not None
    return data[first - begin : last - begin]
