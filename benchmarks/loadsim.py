"""Load simulation: loop-body time, offline speed, E_max and bandwidth per variant, targets.

Defaults throughout: 1 kHz, motor lag 2 ms, sensor noise on, the as-built bench 1 % heavier and
with 20 % more friction than the model the controllers know, flywheels chosen by the selector.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Iterator

from benchmarks.report import Figure, median_seconds
from trackbench.loadsim import VARIANTS, RunConfig, simulate, summary
from trackbench.loadsim.frequency import bandwidth_hz
from trackbench.loadsim.runner import build, choose_flywheels
from trackbench.loadsim.scenarios import INPUTS
from trackbench.loadsim.target import WheelTarget
from trackbench.loadsim.tuning import design

ACCEPTANCE = 0.05  # physics.md §5: E_max < 5 %
HEADLINE_E = 0.005  # issue 3: variant (d), speed E_max ≤ 0.5 %
HEADLINE_INERTIA = 0.01  # issue 3: simulated equivalent inertia within ±1 %
BANDWIDTH_HZ = 20.0  # the E low-pass cut-off (physics.md §5): G_1 should match G_em up to it


def _loop_body_times_us() -> list[float]:
    """Per-period time of both sides' SideLoop.step (target + controller) over a 3 MPa stop."""
    rig1, rig2 = (build(RunConfig(input="stop", pressure_mpa=3.0, side=s)) for s in (1, 2))
    loop1, plant1, loop2, plant2 = rig1.loop, rig1.plant, rig2.loop, rig2.plant
    samples = []
    clock = time.perf_counter_ns
    for k in range(4000):
        t = k * 0.001
        torque1 = rig1.source.torque(t, plant1.speed)
        torque2 = rig2.source.torque(t, plant2.speed)
        plant1.sense(torque1)
        plant2.sense(torque2)
        start = clock()
        u1 = loop1.step(plant1.measured_torque, plant1.measured_speed)
        u2 = loop2.step(plant2.measured_torque, plant2.measured_speed)
        samples.append((clock() - start) / 1000.0)
        plant1.step(u1, torque1)
        plant2.step(u2, torque2)
    return samples


def figures() -> Iterator[Figure]:
    times = sorted(_loop_body_times_us())
    yield Figure("loop body, both sides: median", statistics.median(times), "µs", 25.0)
    yield Figure("loop body, both sides: p99", times[int(0.99 * len(times))], "µs", 100.0)

    twenty = RunConfig(input="stop", duration_s=20.0)
    wall = median_seconds(lambda: simulate(twenty), repeats=3)
    yield Figure("offline 20 s stop, faster than real time", 20.0 / wall, "×", 200.0, "higher")

    for name in INPUTS:
        for variant in VARIANTS:
            s = summary(simulate(RunConfig(input=name, variant=variant)))
            yield Figure(
                f"speed E_max, {name}, variant ({variant})",
                s["speed_e_max"],
                "",
                ACCEPTANCE,
                note=f"J = {s['bench_inertia_kgm2']:g} kg·m², masked {s['masked_samples']}",
            )
    stop = RunConfig(input="stop")
    target = WheelTarget.of(stop.vehicle, stop.road, stop.side)
    j = choose_flywheels(stop, target).inertia_kgm2
    for variant in VARIANTS:
        yield Figure(
            f"bandwidth ±5 %/±5°, variant ({variant})",
            bandwidth_hz(design(stop.bench, j), target.inertia_kgm2, variant),
            "Hz",
            BANDWIDTH_HZ,
            "higher",
            note=f"J = {j:g} kg·m² (1 MPa stop's flywheels)",
        )

    for side in (2, 1):
        for pressure in (1.0, 2.0, 3.0):
            s = summary(simulate(RunConfig(input="stop", pressure_mpa=pressure, side=side)))
            lock = f", wheel locked {s['locked_samples']} ms" if s["locked_samples"] else ""
            yield Figure(
                f"(d) stop {pressure:g} MPa side {side}: speed E_max",
                s["speed_e_max"],
                "",
                HEADLINE_E,
                note=f"masked {s['masked_samples']}, removed {s['removed_samples']}{lock}",
            )
            yield Figure(
                f"(d) stop {pressure:g} MPa side {side}: |inertia error|",
                abs(s["inertia_error"]),
                "",
                HEADLINE_INERTIA,
            )
