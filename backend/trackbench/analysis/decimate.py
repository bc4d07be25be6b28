"""Min/max decimation for plotting: a browser draws 2 000 points, not 60 000, and loses no peak.

Plain subsampling drops the one-sample spikes an engineer looks for; keeping each bucket's
minimum and maximum keeps every extreme, with its sign and its order in the bucket.
"""

from __future__ import annotations

import numpy as np


def minmax(data: np.ndarray, columns: list[int], points: int) -> np.ndarray:
    """At most `points` rows: column 0 the time (data[:, 0], t_s), then `columns` in order.

    The samples are split into points/2 buckets of equal size (±1 sample, as np.array_split).
    Each bucket gives two rows, at the times of its first and its last sample; per channel, the
    bucket's minimum and maximum in the order they occur in it (the earlier one first). NaN is
    ignored; a channel that is NaN throughout a bucket gives NaN there. With no more samples than
    `points`, the samples themselves are returned (a copy of those columns).
    """
    if points < 2 or points % 2:
        raise ValueError(f"points: expected an even number ≥ 2, got {points}")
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
    buckets = points // 2
    size, longer = divmod(n, buckets)  # the first `longer` buckets hold one sample more
    split = longer * (size + 1)
    width = source.shape[1]
    halves = [
        source[:split].reshape(longer, size + 1, width),
        source[split:].reshape(buckets - longer, size, width),
    ]
    return np.concatenate([_bucket_rows(half, picks) for half in halves if half.shape[0]])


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
