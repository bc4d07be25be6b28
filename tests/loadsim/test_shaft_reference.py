"""The shaft's reference (issue 14): the filter's discrete model driven by the feed-forward
carries exactly the targets it was given, for any delay, and the reference's state is a
trajectory of that model."""

from __future__ import annotations

import math

import pytest

from trackbench.loadsim.shaft_observer import ObserverModel, ShaftObserver
from trackbench.loadsim.shaft_reference import ShaftReference

H = 0.001
J_RED = 48.75


def model(delay: int, lag_s: float = 0.003, stiffness: float = 1e5) -> ObserverModel:
    c = 2 * 0.36 * math.sqrt(stiffness * J_RED)
    return ObserverModel(J_RED, stiffness, c, lag_s, H, 5.0, 0.01, 5.0, delay_periods=delay)


def target(n: int) -> float:
    """A kink into a ramp that bends: zero, 10 N·m/ms, then slowing; a step in it at 80."""
    if n < 20:
        return 0.0
    return 10.0 * (n - 20) - 0.04 * (n - 20) ** 2 + (150.0 if n >= 80 else 0.0)


@pytest.mark.parametrize("delay", [1, 2, 3])
@pytest.mark.parametrize("stiffness", [1e5, 4e5])
def test_the_model_driven_by_the_feed_forward_carries_the_targets(delay, stiffness):
    """T_s[m] = y[m] on the model itself (its own `ShaftObserver.predict`), with the brakes'
    differential and a disturbance cancelled as well."""
    m = model(delay, stiffness=stiffness)
    plant, reference = ShaftObserver(m), ShaftReference(m)
    ahead = delay + 2

    def brakes(n: int) -> float:  # w[n], known ahead here; none before the commands can act
        return 40.0 * math.sin((n - 10) / 15.0) if n >= 10 else 0.0

    carried = []
    for n in range(150):
        carried.append(plant.shaft_torque_nm)
        targets = [target(n + i) for i in range(1, ahead + 1)]
        forward = reference.step(targets, brakes(n + ahead - 1), 0.0)
        plant.predict(forward, brakes(n))
    assert max(abs(carried[n] - target(n)) for n in range(150)) < 1e-6


def test_the_reference_state_is_the_models_own():
    """(φ_r, ω_r) after each step obey k·φ_r + c·ω_r = y[k+1] and
    φ_r[k+1] = φ_r[k] + Ts·ω_r[k+1]."""
    m = model(2)
    reference = ShaftReference(m)
    before = reference.twist_rad
    for n in range(60):
        reference.step([target(n + i) for i in range(1, 5)], 0.0, 0.0)
        twist, rate = reference.twist_rad, reference.twist_rate_rad_s
        torque = m.stiffness_nm_rad * twist + m.damping_nm_s * rate
        assert torque == pytest.approx(target(n + 1), abs=1e-9)
        assert twist == pytest.approx(before + H * rate, abs=1e-15)
        before = twist
