"""The shaft feedback placed through the motors (issue 14): the poles where they were asked for,
every closed-loop pole damped on shafts unlike the datasheet's, and a step in T_d on the
two-spindle plant that reads the damping placed — also when it is placed too low."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.linalg import expm

from tests.loadsim.test_shaft_observer import J, model
from trackbench.analysis.modes import least_damped
from trackbench.loadsim import Axle, axle_loop
from trackbench.loadsim.axle_loop import SHAFT_LOOP_DAMPING, SHAFT_LOOP_RATIO, feedback_gains
from trackbench.loadsim.shaft_feedback import mode_states, wanted_poles
from trackbench.loadsim.shaft_step import free_response, shaft_step

H = 0.001
REDUCED = J / 2
# issue 14's robustness range: k ×0.5…×2 of the datasheet's 200 kN·m/rad, ζ 0.1…0.5
SHAFTS = [
    Axle(stiffness_nm_rad=2e5 * k, damping_ratio=z, meter_noise_nm=0.0)
    for k, z in itertools.product((0.5, 1.0, 2.0), (0.1, 0.3, 0.5))
]


def exact_damping(
    axle: Axle, gains: tuple[float, ...], lag_s: float, delay_periods: int = 1
) -> float:
    """The least ζ of the exact closed loop: the mode and a first-order motor of `lag_s` held
    over each period (zero-order hold, not the filter's discretisation), `delay_periods` of
    delay, state (φ, ω_d, Δ_m, q_1…q_n) fed back by `gains` (its estimate is the filter's
    task); poles that decay within a period are left out, as `least_damped` leaves them."""
    k = axle.stiffness_nm_rad
    c = 2.0 * axle.damping_ratio * math.sqrt(k * REDUCED)
    a = np.array([[0, 1, 0], [-k / REDUCED, -c / REDUCED, 1 / REDUCED], [0, 0, -1 / lag_s]])
    b = np.array([[0.0], [0.0], [1.0 / lag_s]])
    held = expm(np.block([[a, b], [np.zeros((1, 4))]]) * H)
    size = 3 + delay_periods
    loop = np.zeros((size, size))
    loop[:3, :3], loop[:3, 3:4] = held[:3, :3], held[:3, 3:]
    for i in range(3, size - 1):
        loop[i, i + 1] = 1.0  # the queue moves on
    loop[size - 1] = [-g for g in gains]  # the command, applied n periods later
    poles = np.linalg.eigvals(loop).astype(complex)
    s = np.log(poles[np.abs(poles) > math.exp(-1.0)]) / H  # gone within a period: no mode
    return float(np.min(-s.real / np.abs(s)))


def test_the_gains_place_the_poles_asked_for():
    m = model()
    a, b, _, _ = m.matrices()
    size = mode_states(m)
    a, b = a[:size, :size], b[:size, np.newaxis]
    natural = math.sqrt(m.stiffness_nm_rad / m.reduced_inertia_kgm2)
    wanted = wanted_poles(m, SHAFT_LOOP_RATIO * natural, SHAFT_LOOP_DAMPING)
    placed = np.linalg.eigvals(a - b @ np.array([feedback_gains(m)]))
    assert_allclose(np.sort_complex(placed), np.sort_complex(np.array(wanted)), atol=1e-9)


@pytest.mark.parametrize(
    "axle", SHAFTS, ids=lambda a: f"k{a.stiffness_nm_rad:.0f}-z{a.damping_ratio}"
)
def test_every_pole_of_the_exact_loop_is_damped_with_the_motors_in_the_design(axle):
    """With the motors of the configuration (2 ms) and slower ones (3 ms: the twin as built)."""
    gains = feedback_gains(model(axle))
    assert exact_damping(axle, gains, 0.002) >= 0.95
    assert exact_damping(axle, gains, 0.003) >= 0.85


@pytest.mark.parametrize(
    "axle", SHAFTS, ids=lambda a: f"k{a.stiffness_nm_rad:.0f}-z{a.damping_ratio}"
)
def test_placed_for_two_periods_of_delay_the_loop_is_damped_there(axle):
    """The twin in lockstep: the drives' 3 ms behind the plant's period and the link's. The
    gains placed for that model damp the exact loop to ζ ≥ 0.8 (measured: 0.81 at k ×2, ζ 0.1,
    where the filter's Euler steps and the zero-order hold differ most; ≥ 0.95 on soft shafts)."""
    m = model(axle, motor_lag_s=0.003, delay_periods=2)
    gains = feedback_gains(m)
    assert len(gains) == mode_states(m) == 5
    assert exact_damping(axle, gains, 0.003, delay_periods=2) >= 0.8


def test_gains_for_the_mode_alone_ring_through_the_motors():
    """The rule before (K_φ = J_red·ω_cl² − k, K_ω = 2·ζ_cl·ω_cl·J_red − c at 1.1·ω_n, ζ_cl 1)
    left a pair at ≈ 280 rad/s damped at 0.52 on the stiff, lightly damped shaft."""
    axle = SHAFTS[6]  # k ×2, ζ 0.1
    k = axle.stiffness_nm_rad
    c = 2.0 * axle.damping_ratio * math.sqrt(k * REDUCED)
    w = 1.1 * math.sqrt(k / REDUCED)
    mode_alone = (REDUCED * w * w - k, 2.0 * w * REDUCED - c, 0.0, 0.0)
    assert exact_damping(axle, mode_alone, 0.002) < 0.55


def test_a_step_in_t_d_reads_the_damping_placed(monkeypatch):
    """On the two-spindle plant, the loop on the shaft it identified: the least damped mode of
    the shaft torque's free response after a step; placed at ζ_cl 0.25, it reads 0.25 (the
    check fails)."""
    mode = least_damped(free_response(shaft_step(SHAFTS[4])), H)
    assert mode is None or mode.damping_ratio >= 0.9
    monkeypatch.setattr(axle_loop, "SHAFT_LOOP_DAMPING", 0.25)
    mode = least_damped(free_response(shaft_step(SHAFTS[4])), H)
    assert mode is not None
    assert_allclose(mode.damping_ratio, 0.25, atol=0.01)
