"""Min/max decimation: every extreme kept, in order, on the buckets' first and last times."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numpy.testing import assert_array_equal

from trackbench.analysis.decimate import minmax, minmax_blocks


def samples(n: int, channels: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    data = rng.normal(size=(n, channels + 1))
    data[:, 0] = np.arange(n) * 0.001
    return data


def reference(data: np.ndarray, columns: list[int], points: int) -> np.ndarray:
    """The definition, one bucket and channel at a time."""
    if len(data) <= points:
        return data[:, [0, *columns]]
    rows = []
    for bucket in np.array_split(np.arange(len(data)), points // 2):
        first, last = [data[bucket[0], 0]], [data[bucket[-1], 0]]
        for c in columns:
            values = data[bucket, c]
            kept = [i for i, v in enumerate(values) if not math.isnan(v)]
            if not kept:
                first.append(math.nan)
                last.append(math.nan)
                continue
            low = min(kept, key=lambda i: values[i])  # the first occurrence of the minimum
            high = max(kept, key=lambda i: values[i])
            a, b = sorted((low, high))
            first.append(values[a])
            last.append(values[b])
        rows += [first, last]
    return np.array(rows, dtype=np.float64).reshape(-1, len(columns) + 1)


def test_every_channels_global_min_and_max_survive_exactly():
    data = samples(60_000, 25)
    data[12_345, 3] = 40.0  # one-sample spikes of either sign
    data[50_001, 7] = -40.0
    out = minmax(data, list(range(1, 26)), 2000)
    assert out.shape == (2000, 26)
    assert_array_equal(out[:, 1:].max(axis=0), data[:, 1:].max(axis=0))
    assert_array_equal(out[:, 1:].min(axis=0), data[:, 1:].min(axis=0))
    assert out[:, 3].max() == 40.0 and out[:, 7].min() == -40.0


def test_rows_sit_on_the_first_and_last_time_of_equal_buckets():
    data = samples(10_001, 2)  # 10 001 into 1 000 buckets: one of 11 samples, 999 of 10
    out = minmax(data, [1, 2], 2000)
    buckets = np.array_split(np.arange(10_001), 1000)
    assert_array_equal(out[0::2, 0], [data[b[0], 0] for b in buckets])
    assert_array_equal(out[1::2, 0], [data[b[-1], 0] for b in buckets])
    assert np.all(np.diff(out[:, 0]) > 0)  # strictly increasing: each bucket has ≥ 2 samples


def test_columns_come_back_in_the_order_asked():
    data = samples(5000, 4)
    out = minmax(data, [3, 1], 100)
    assert_array_equal(out, reference(data, [3, 1], 100))
    assert out[:, 1].max() == data[:, 3].max() and out[:, 2].max() == data[:, 1].max()


def test_minimum_and_maximum_keep_their_order_in_the_bucket():
    t = np.arange(6) * 0.1
    up = np.array([0.0, -3.0, 1.0, 5.0, 2.0, 0.0])  # minimum first
    down = np.array([0.0, 5.0, 1.0, -3.0, 2.0, 0.0])  # maximum first: a positive spike
    out = minmax(np.column_stack([t, up, down]), [1, 2], 2)
    assert_array_equal(out, [[0.0, -3.0, 5.0], [0.5, 5.0, -3.0]])


def test_nan_is_ignored_and_an_all_nan_bucket_gives_nan_without_warnings():
    data = samples(400, 3)
    data[:100, 1] = np.nan  # channel 1: NaN throughout the first 5 buckets of 20 samples
    data[::3, 2] = np.nan  # channel 2: some NaN in every bucket
    data[:, 3] = np.nan  # channel 3: NaN everywhere
    out = minmax(data, [1, 2, 3], 40)  # pytest turns any RuntimeWarning into an error
    assert np.isnan(out[:10, 1]).all() and not np.isnan(out[10:, 1]).any()
    assert not np.isnan(out[:, 2]).any()
    assert out[:, 2].max() == np.nanmax(data[:, 2]) and out[:, 2].min() == np.nanmin(data[:, 2])
    assert np.isnan(out[:, 3]).all()
    assert_array_equal(out, reference(data, [1, 2, 3], 40))


def test_infinities_are_values_like_any_other():
    data = samples(100, 1)
    data[10, 1], data[60, 1] = np.inf, -np.inf  # the turning radius is ∞ while straight
    out = minmax(data, [1], 10)
    assert out[:, 1].max() == np.inf and out[:, 1].min() == -np.inf
    assert_array_equal(out, reference(data, [1], 10))


@pytest.mark.parametrize("n", [0, 1, 2, 7, 8])
def test_no_more_samples_than_points_returns_them_unchanged(n):
    data = samples(n, 3)
    out = minmax(data, [2, 3], 8)
    assert out.shape == (n, 3)
    assert_array_equal(out, data[:, [0, 2, 3]])
    out[:] = 0.0  # a copy: the caller's samples are not touched
    assert_array_equal(data, samples(n, 3))


def test_one_sample_more_than_points():
    data = samples(9, 1)
    out = minmax(data, [1], 8)
    assert out.shape == (8, 2)
    assert_array_equal(out, reference(data, [1], 8))


@pytest.mark.parametrize("points", [0, 1, 3, -2])
def test_points_must_be_even_and_at_least_two(points):
    with pytest.raises(ValueError, match="points"):
        minmax(samples(100, 1), [1], points)


def test_60000_samples_of_26_channels_to_2000_points_keep_every_extreme():
    """A 60 s run at 1 kHz as the plots ask for it (its speed is `make bench`'s: the service's
    2 000-point query)."""
    data = samples(60_000, 25)
    columns = list(range(1, 26))
    reduced = minmax(data, columns, 2000)
    assert reduced.shape == (2000, 26)
    np.testing.assert_array_equal(reduced[:, 1:].max(axis=0), data[:, 1:].max(axis=0))
    np.testing.assert_array_equal(reduced[:, 1:].min(axis=0), data[:, 1:].min(axis=0))


@st.composite
def recordings(draw: st.DrawFn) -> tuple[np.ndarray, list[int], int]:
    n = draw(st.integers(0, 300))
    channels = draw(st.integers(1, 4))
    values = draw(
        hnp.arrays(
            np.float64,
            (n, channels),
            elements=st.floats(allow_nan=True, allow_infinity=True, width=64)
            | st.sampled_from([0.0, -0.0, 1.0]),  # ties
        )
    )
    data = np.column_stack([np.arange(n, dtype=np.float64), values])
    columns = draw(st.lists(st.integers(1, channels), min_size=1, max_size=4))
    points = 2 * draw(st.integers(1, 40))
    return data, columns, points


@settings(max_examples=150, deadline=None)
@given(recordings())
def test_matches_the_definition(case):
    data, columns, points = case
    out = minmax(data, columns, points)
    assert out.shape == (min(len(data), points), len(columns) + 1)
    assert_array_equal(out, reference(data, columns, points))


@settings(max_examples=100, deadline=None)
@given(recordings())
def test_extremes_of_every_channel_survive(case):
    data, columns, points = case
    out = minmax(data, columns, points)
    for k, c in enumerate(columns, start=1):
        values = data[:, c][~np.isnan(data[:, c])]
        kept = out[:, k][~np.isnan(out[:, k])]
        assert (values.size == 0) == (kept.size == 0)
        if values.size:
            assert kept.max() == values.max() and kept.min() == values.min()
            assert np.isin(kept, values).all()  # no value is made up


@settings(max_examples=150, deadline=None)
@given(recordings(), st.lists(st.integers(0, 300), max_size=6))
def test_block_by_block_gives_the_same_rows(case, cuts):
    """A stored run is reduced chunk by chunk: any split of the samples, empty blocks too, gives
    minmax's rows of the whole."""
    data, columns, points = case
    blocks = np.split(data, sorted(c % (len(data) + 1) for c in cuts))
    assert_array_equal(
        minmax_blocks(iter(blocks), len(data), columns, points), minmax(data, columns, points)
    )


def test_blocks_that_do_not_add_up_to_the_total_are_refused():
    data = samples(100, 2)
    with pytest.raises(ValueError, match="expected 101 samples"):
        minmax_blocks([data[:50], data[50:]], 101, [1], 10)
    with pytest.raises(ValueError, match="expected 20 samples"):
        minmax_blocks([data[:10]], 20, [1], 40)
