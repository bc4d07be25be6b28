"""Vehicle model (issue 2): vectorised states, time-domain stop, closed forms vs integrals."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from benchmarks.report import Figure, median_seconds
from trackbench.physics import (
    BrakeSystem,
    PressureProfile,
    Road,
    Vehicle,
    evaluate_states,
    ground,
    integrals,
    simulate_stop,
    speed_from_spindle_rpm,
)

N_STATES = 1_000_000


def _random_states(n: int, seed: int = 1) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    phi1 = rng.uniform(0.1, 0.7, n)
    return (
        phi1,
        phi1 + rng.uniform(0.0, 0.7, n),
        np.radians(rng.uniform(-12, 12, n)),
        np.radians(rng.uniform(-12, 12, n)),
        rng.uniform(0, 1.5e5, n),
        rng.uniform(0, 1.5e5, n),
        rng.uniform(0, 20, n),
    )


def quasi_static() -> Figure:
    vehicle, states = Vehicle(), _random_states(N_STATES)
    seconds = median_seconds(lambda: evaluate_states(vehicle, *states), repeats=5)
    return Figure("10^6 quasi-static states (one core)", seconds, "s", 0.2)


def stop_speed() -> Figure:
    """A stop of about 15 s: 2100 rpm (≈ 65 km/h), 0.5 MPa, horizontal road."""
    vehicle = Vehicle()
    args = (
        vehicle,
        Road(),
        BrakeSystem(),
        PressureProfile.constant(0.5),
        speed_from_spindle_rpm(vehicle, 2100.0),
    )
    duration = simulate_stop(*args).t_s[-1]
    seconds = median_seconds(lambda: simulate_stop(*args))
    return Figure(
        "time-domain stop, faster than real time",
        duration / seconds,
        "×",
        500,
        better="higher",
        note=f"a {duration:.1f} s stop in {seconds * 1e3:.1f} ms",
    )


def closed_form_agreement(samples: int = 200) -> Figure:
    """Largest relative difference of λ and M_μ (combined slope) from the integrals."""
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(samples):
        L = rng.uniform(2, 6)
        x0, mu1, mu2 = rng.uniform(-1, 1) * L / 6, rng.uniform(0.05, 1), rng.uniform(0.05, 1)
        n1, n2 = rng.uniform(1e4, 3e5, 2)
        capacity = mu1 * n1 + mu2 * n2
        f_lat, s = rng.uniform(-0.99, 0.99) * capacity, rng.choice([1.0, -1.0])
        tracks = [
            (mu, lambda x, n=n, x0=x0, L=L: float(ground.normal_load_per_length(x, n, x0, L)))
            for mu, n in ((mu1, n1), (mu2, n2))
        ]
        lam = float(ground.turning_centre_offset(x0, f_lat, capacity, s, L))
        lam_num = integrals.solve_turning_centre(tracks, f_lat, s, L)
        moment = sum(
            float(ground.track_steering_moment(mu, n, x0, lam_num, L))
            for mu, n in ((mu1, n1), (mu2, n2))
        )
        moment_num = integrals.steering_moment(tracks, lam_num, L)
        worst = max(worst, abs(lam - lam_num) / L, abs(moment - moment_num) / moment_num)
    return Figure(
        "closed forms vs integrals, worst relative",
        worst,
        "",
        1e-9,
        note=f"{samples} random combined-slope states",
    )


def figures() -> Iterator[Figure]:
    yield quasi_static()
    yield stop_speed()
    yield closed_form_agreement()
