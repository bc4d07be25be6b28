"""Load simulation: loop-body time, offline speed, E_max and bandwidth per variant, targets.

Defaults throughout: 1 kHz, motor lag 2 ms, sensor noise on, the as-built bench 1 % heavier and
with 20 % more friction than the model the controllers know, flywheels chosen by the selector.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Iterator

from benchmarks.report import Figure, median_seconds
from trackbench.analysis.offline import axle_summary, summary
from trackbench.loadsim import (
    VARIANTS,
    AxleBench,
    AxleLoop,
    RunConfig,
    simulate,
    simulate_axle,
)
from trackbench.loadsim.frequency import bandwidth_hz
from trackbench.loadsim.runner import build, choose_flywheels
from trackbench.loadsim.scenarios import INPUTS, make_input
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


def _axle_loop_times_us() -> list[float]:
    """Per-period time of AxleLoop.step (coupled target + common and differential mode)."""
    config = RunConfig(input="stop", pressure_mpa=3.0, layout="axle")
    w0 = 1500.0 * 2.0 * 3.141592653589793 / 60.0
    rig = AxleBench.at_speed(config.bench, config.axle, (97.5, 97.5), w0)
    loop = AxleLoop(config.vehicle, config.road, config.bench, "d", w0, 0.001, 97.5)
    stops = [make_input("stop", config.brakes, 3.0, 0.001) for _ in range(2)]
    left, right = rig.left, rig.right
    samples = []
    clock = time.perf_counter_ns
    for k in range(4000):
        t = k * 0.001
        torque_l, torque_r = stops[0].torque(t, left.speed), stops[1].torque(t, right.speed)
        rig.sense(torque_l, torque_r)
        start = clock()
        u_l, u_r = loop.step(
            left.measured_torque,
            right.measured_torque,
            left.measured_speed,
            right.measured_speed,
            rig.shaft.measured_torque_nm,
        )
        samples.append((clock() - start) / 1000.0)
        rig.step(u_l, u_r, torque_l, torque_r)
    return samples


def figures() -> Iterator[Figure]:
    yield from _loop_body_figures()
    twenty = RunConfig(input="stop", duration_s=20.0)
    wall = median_seconds(lambda: simulate(twenty), repeats=3)
    yield Figure("offline 20 s stop, faster than real time", 20.0 / wall, "×", 200.0, "higher")
    yield from _variant_figures()
    yield from _bandwidth_figures()
    yield from _single_side_stop_figures()
    yield from _axle_stop_figures()


def _loop_body_figures() -> Iterator[Figure]:
    """Median and p99 of each loop body's time per period: both SideLoops, the AxleLoop."""
    times = sorted(_loop_body_times_us())
    yield Figure("loop body, both sides: median", statistics.median(times), "µs", 25.0)
    yield Figure("loop body, both sides: p99", times[int(0.99 * len(times))], "µs", 100.0)
    times = sorted(_axle_loop_times_us())
    yield Figure("loop body, hard axle (AxleLoop): median", statistics.median(times), "µs", 25.0)
    yield Figure("loop body, hard axle (AxleLoop): p99", times[int(0.99 * len(times))], "µs", 100.0)


def _variant_figures() -> Iterator[Figure]:
    """Speed E_max of each input under each variant."""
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


def _bandwidth_figures() -> Iterator[Figure]:
    """Each variant's bandwidth at the stop's flywheels."""
    stop = RunConfig(input="stop")
    target = WheelTarget.of(stop.vehicle, stop.road, stop.side)
    j = choose_flywheels(stop, target).inertia_kgm2
    for variant in VARIANTS:
        # the issue asks for each variant's bandwidth; only (d), the one the worker runs, has a
        # target (E's 20 Hz cut-off); (a)–(c) are the paper's steps towards it, for comparison
        chosen = variant == "d"
        yield Figure(
            f"bandwidth ±5 %/±5°, variant ({variant})",
            bandwidth_hz(design(stop.bench, j), target.inertia_kgm2, variant),
            "Hz",
            BANDWIDTH_HZ if chosen else 0.0,
            "higher",
            note=f"J = {j:g} kg·m²" + ("" if chosen else "; for comparison, no target"),
        )


def _single_side_stop_figures() -> Iterator[Figure]:
    """Variant (d)'s speed E_max and inertia error on the stops of a single spindle."""
    for pressure in (1.0, 2.0, 3.0):  # side 2 on a single spindle: it never saturates
        s = summary(simulate(RunConfig(input="stop", pressure_mpa=pressure, side=2)))
        yield Figure(
            f"(d) stop {pressure:g} MPa single side 2: speed E_max",
            s["speed_e_max"],
            "",
            HEADLINE_E,
            note=f"masked {s['masked_samples']}, removed {s['removed_samples']}",
        )
        yield Figure(
            f"(d) stop {pressure:g} MPa single side 2: |inertia error|",
            abs(s["inertia_error"]),
            "",
            HEADLINE_INERTIA,
        )


def _axle_stop_figures() -> Iterator[Figure]:
    """Variant (d)'s speed E_max, inertia error and chamber torque E_max on the hard axle."""
    for pressure in (1.0, 2.0, 3.0):  # both sides on the hard-axle bench (the paper's)
        s = axle_summary(simulate_axle(RunConfig(pressure_mpa=pressure, layout="axle")))
        sides = ", ".join(s["saturated_sides"]) or "none"
        yield Figure(
            f"(d) stop {pressure:g} MPa hard axle: speed E_max",
            s["speed_e_max"],
            "",
            HEADLINE_E,
            note=f"saturated: {sides}; masked {s['masked_samples']}",
        )
        yield Figure(
            f"(d) stop {pressure:g} MPa hard axle: |inertia error|",
            abs(s["inertia_error"]),
            "",
            HEADLINE_INERTIA,
        )
        if s["chamber_torque_e_max"] is not None:
            peak = s["peak_motor_torque_nm"]
            yield Figure(
                f"(d) stop {pressure:g} MPa hard axle: chamber torque E_max",
                s["chamber_torque_e_max"],
                "",
                ACCEPTANCE,
                note=f"to standstill; peak T_d/i_r {s['peak_transfer_torque_nm']:.0f} N·m, motors "
                f"{peak['left']:.0f} / {peak['right']:.0f} N·m",
            )
