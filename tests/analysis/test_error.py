"""E per channel (physics.md §5): masking near zero, spike removal, filtering, the inertia fit."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from trackbench.analysis import equivalent_inertia, hampel, lowpass, relative_error

FS = 1000.0


def stop(n: int = 5000) -> np.ndarray:
    return np.linspace(100.0, 0.0, n)  # a linear stop to zero


def test_constant_ratio_gives_that_error_and_masks_the_last_tenth_and_the_edges():
    vehicle = stop()
    e = relative_error(1.002 * vehicle, vehicle, FS)
    # |x_vehicle| < 10 % of the 100 rad/s peak: the last 500 of 5000 samples (the filter keeps
    # a straight line straight), and the first 25 ms where the filter settles
    edge = round(0.025 * FS)
    assert e.masked == int(np.count_nonzero(vehicle < 10.0)) + edge == 500 + edge
    assert np.isnan(e.error[-500:]).all() and np.isnan(e.error[:edge]).all()
    assert not np.isnan(e.error[edge:-500]).any()
    assert_allclose(e.e_max, 0.002, rtol=1e-3)
    kept = vehicle[edge:-500]
    assert_allclose(e.rms_error, 0.002 * np.sqrt(np.mean(kept**2)), rtol=1e-3)
    assert e.removed == 0 and e.samples == 5000


def test_the_difference_in_the_channels_unit_covers_a_reference_passing_through_zero():
    """Step 6: a transfer torque swinging through zero with the bench 3 N·m off everywhere:
    E masks the samples near zero, the difference keeps all but the edges."""
    t = np.arange(5000) / FS
    vehicle = 110.0 * np.sin(2 * np.pi * 0.5 * t)
    e = relative_error(vehicle + 3.0, vehicle, FS)
    assert_allclose([e.difference_rms, e.difference_peak], [3.0, 3.0], rtol=1e-6)
    assert e.masked > 250  # |T_d| < 11 N·m: 2·asin(0.1)/π = 6.4 % of a sine, and the edges
    assert e.e_max > 0.25  # 3 N·m over 11 N·m: what E says where T_d is small
    flat = relative_error(np.full(5000, 2.0), np.zeros(5000), FS)  # T_d ≈ 0 (1 MPa)
    assert_allclose([flat.difference_rms, flat.difference_peak], [2.0, 2.0], rtol=1e-9)


def test_isolated_spike_is_removed_and_counted_not_reported():
    rng = np.random.default_rng(1)
    vehicle = stop()
    bench = vehicle + rng.normal(0.0, 0.01, vehicle.size)
    bench[1000] += 5.0  # an acquisition spike of 6 % at 80 rad/s
    e = relative_error(bench, vehicle, FS)
    assert e.removed >= 1
    assert e.e_max < 5e-4


def test_hampel_replaces_outliers_by_the_window_median():
    x = np.zeros(200)
    x[50] = 1.0
    y, out = hampel(x + np.sin(np.arange(200) * 0.01) * 1e-3)
    assert out[50] and np.count_nonzero(out) == 1
    assert abs(y[50]) < 1e-2


def test_lowpass_has_no_phase_shift():
    t = np.arange(4000) / FS
    x = np.sin(2 * np.pi * 2.0 * t)  # 2 Hz, well inside 20 Hz
    assert_allclose(lowpass(x, FS)[500:-500], x[500:-500], atol=1e-3)


def test_equivalent_inertia_from_torque_and_speed():
    t = np.arange(3000) / FS
    torque = -1000.0 - 500.0 * np.sin(3.0 * t)
    speed = 100.0 + np.concatenate(([0.0], np.cumsum((torque[1:] + torque[:-1]) / 2) / FS)) / 80.0
    assert_allclose(equivalent_inertia(t, speed, torque), 80.0, rtol=1e-9)
