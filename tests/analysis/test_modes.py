"""A response's modes by the matrix pencil: exact on known sums of damped exponentials, close
under noise, a delay's kink not taken for a mode."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal

from trackbench.analysis.modes import least_damped, modes
from trackbench.physics.validation import ParameterError

H = 0.001
T = np.arange(400) * H


def ringing(natural: float, damping: float, amplitude: float = 1.0) -> np.ndarray:
    """A damped pair a·e^(−ζωt)·cos(ω_d·t) (its amplitude at t = 0 is a)."""
    damped = natural * math.sqrt(1.0 - damping * damping)
    return amplitude * np.exp(-damping * natural * T) * np.cos(damped * T)


def test_a_pair_and_a_real_pole_are_found_exactly():
    y = ringing(60.0, 0.2) + 0.5 * np.exp(-300.0 * T)
    found = {round(m.natural_rad_s): m for m in modes(y, H)}
    assert set(found) == {60, 300}
    assert_allclose(found[60].damping_ratio, 0.2, atol=1e-9)
    assert_allclose(found[60].amplitude, 1.0, atol=1e-9)
    assert_allclose(found[300].damping_ratio, 1.0, atol=1e-12)
    assert_allclose(found[300].amplitude, 0.5, atol=1e-9)
    assert least_damped(y, H) == found[60]


def test_a_second_order_step_response_gives_its_damping_ratio():
    """The ZOH-discretised system ω²/(s² + 2ζωs + ω²): its step response minus 1 is its modes."""
    natural, damping = 80.0, 0.35
    a = np.array([[0.0, 1.0], [-(natural**2), -2.0 * damping * natural]])
    system = signal.cont2discrete((a, np.array([[0.0], [natural**2]]), np.eye(1, 2), 0.0), H)
    _, (step,) = signal.dstep((*system[:4], H), n=T.size)
    mode = least_damped(step[:, 0] - 1.0, H)
    assert mode is not None
    assert_allclose((mode.natural_rad_s, mode.damping_ratio), (natural, damping), rtol=1e-6)


def test_with_noise_a_looser_rank_keeps_the_mode():
    noisy = ringing(60.0, 0.2) + 1e-3 * np.random.default_rng(0).standard_normal(T.size)
    mode = least_damped(noisy, H, tolerance=1e-2)
    assert mode is not None
    assert_allclose((mode.natural_rad_s, mode.damping_ratio), (60.0, 0.2), rtol=0.01)


def test_a_delays_kink_is_not_a_mode():
    """Two periods at −1 before a decay at 100 rad/s (a loop's delay): the fit draws the kink
    with a pole that decays within a period, which is no mode of the loop."""
    y = np.concatenate([[-1.0, -1.0], -np.exp(-100.0 * T[:-2])])
    assert any(m.damping_ratio * m.natural_rad_s * H > 1.0 for m in modes(y, H))
    mode = least_damped(y, H)
    assert mode is not None
    assert_allclose((mode.natural_rad_s, mode.damping_ratio), (100.0, 1.0), rtol=1e-9)


def test_a_zero_response_has_no_mode_and_bad_input_is_refused():
    assert least_damped(np.zeros(50), H) is None
    with pytest.raises(ParameterError, match="response"):
        modes(np.ones(5), H)
    with pytest.raises(ParameterError, match="response"):
        modes(np.array([1.0, np.nan] * 10), H)
