"""Min/max decimation for plotting: a browser draws 2 000 points, not 60 000, and loses no peak.

Plain subsampling drops the one-sample spikes an engineer looks for; keeping each bucket's
minimum and maximum keeps every extreme, with its sign and its order in the bucket.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np


def minmax(data: np.ndarray, columns: list[int], points: int) -> np.ndarray:
    """At most `points` rows: column 0 the time (data[:, 0], t_s), then `columns` in order.

    The samples are split into points/2 buckets of equal size (±1 sample, as np.array_split).
    Each bucket gives two rows, at the times of its first and its last sample; per channel, the
    bucket's minimum and maximum in the order they occur in it (the earlier one first). NaN is
    ignored; a channel that is NaN throughout a bucket gives NaN there. With no more samples than
    `points`, the samples themselves are returned (a copy of those columns).
    """
    _check(points)
    data = np.asarray(data, dtype=np.float64)
    wanted = [0, *columns]
    n = data.shape[0]
    if n <= points:
        return data[:, wanted]
    # Gathering columns costs a pass over the data: only worth it when few are wanted.
    if 2 * len(wanted) > data.shape[1]:
        source, picks = data, wanted
    else:
        source, picks = np.take(data, wanted, axis=1), list(range(len(wanted)))
    sizes = np.diff(_bucket_edges(n, points // 2))
    return np.concatenate(_complete_buckets(source, sizes, picks))


def minmax_blocks(
    blocks: Iterable[np.ndarray], total: int, columns: list[int], points: int | None
) -> np.ndarray:
    """`minmax` of the samples given block by block (a stored run, chunk by chunk), `total`
    of them in all: the same rows, holding one block and one unfinished bucket at a time, so a
    run of any length reduces in bounded memory (issue 15: a run-hour is ≈ 750 MB of float64).
    `points` None: every sample, those columns."""
    if points is not None:
        _check(points)
    wanted = [0, *columns]
    picked = (np.asarray(block, dtype=np.float64)[:, wanted] for block in blocks)
    if points is None or total <= points:
        rows = np.concatenate([np.empty((0, len(wanted))), *picked])
        _check_total(len(rows), total)
        return rows
    edges, picks = _bucket_edges(total, points // 2), list(range(len(wanted)))
    out, carry, start, bucket = [], np.empty((0, len(wanted))), 0, 0
    for block in picked:
        buffer = np.concatenate([carry, block])
        done = int(np.searchsorted(edges, start + len(buffer), side="right")) - 1
        cut = int(edges[done]) - start
        out.extend(_complete_buckets(buffer[:cut], np.diff(edges[bucket : done + 1]), picks))
        carry, start, bucket = buffer[cut:], int(edges[done]), done
    _check_total(start + len(carry), total)
    return np.concatenate(out)


def _check(points: int) -> None:
    if points < 2 or points % 2:
        raise ValueError(f"points: expected an even number ≥ 2, got {points}")


def _check_total(given: int, total: int) -> None:
    if given != total:
        raise ValueError(f"blocks: expected {total} samples in all, got {given}")


def _bucket_edges(n: int, buckets: int) -> np.ndarray:
    """Where each of `buckets` buckets of n samples begins, and n: np.array_split's sizes."""
    size, longer = divmod(n, buckets)
    sizes = np.full(buckets, size)
    sizes[:longer] += 1
    return np.concatenate([[0], np.cumsum(sizes)])


def _complete_buckets(source: np.ndarray, sizes: np.ndarray, picks: list[int]) -> list[np.ndarray]:
    """Two rows per bucket of `source`'s columns `picks` (time first), cut into buckets of
    `sizes` (at most two sizes, the longer first, as _bucket_edges makes them)."""
    out, first = [], 0
    for size in np.unique(sizes)[::-1]:
        count = int(np.count_nonzero(sizes == size))
        part = source[first : first + count * size]
        out.append(_bucket_rows(part.reshape(count, size, -1), picks))
        first += count * size
    return out


def _bucket_rows(blocks: np.ndarray, picks: list[int]) -> np.ndarray:
    """Buckets × samples × columns → two rows per bucket of columns `picks` (time first)."""
    low, low_value, high, high_value = (part[:, picks[1:]] for part in _extremes(blocks))
    in_order = low <= high
    rows = np.empty((blocks.shape[0], 2, len(picks)))
    rows[:, 0, 0] = blocks[:, 0, picks[0]]
    rows[:, 1, 0] = blocks[:, -1, picks[0]]
    rows[:, 0, 1:] = np.where(in_order, low_value, high_value)
    rows[:, 1, 1:] = np.where(in_order, high_value, low_value)
    return rows.reshape(-1, len(picks))


def _extremes(blocks: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per bucket and channel: index and value of the minimum, index and value of the maximum.

    argmin/argmax stop at a NaN, so a NaN value shows which channels need the slower pass that
    ignores NaN; channels without NaN (the usual case) cost one argmin and one argmax.
    """
    low = np.argmin(blocks, axis=1)
    high = np.argmax(blocks, axis=1)
    low_value = np.take_along_axis(blocks, low[:, None, :], axis=1)[:, 0, :]
    high_value = np.take_along_axis(blocks, high[:, None, :], axis=1)[:, 0, :]
    with_nan = np.flatnonzero(np.isnan(low_value).any(axis=0))
    if with_nan.size:
        part = blocks[:, :, with_nan]
        missing = np.isnan(part)
        lows = np.where(missing, np.inf, part)
        highs = np.where(missing, -np.inf, part)
        low[:, with_nan] = np.argmin(lows, axis=1)
        high[:, with_nan] = np.argmax(highs, axis=1)
        empty = missing.all(axis=1)
        low_value[:, with_nan] = np.where(empty, np.nan, np.min(lows, axis=1))
        high_value[:, with_nan] = np.where(empty, np.nan, np.max(highs, axis=1))
    return low, low_value, high, high_value
