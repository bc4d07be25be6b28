"""How long a plan's steps should take, for "step n of N, time left" while it runs.

Brake steps: the vehicle model's own stop (physics.simulation.simulate_stop) from the step's entry
speed, the best estimate available before the bench turns. Spin-up: the speed loop
(worker/spin_up.py, bandwidth ω_c = 5 rad/s) first runs at the motor's torque limit, accelerating
the bench's inertia J until the error is e_s = T_max / (J·ω_c); then the error decays as
e^(−ω_c·t) down to the tolerance; then the settle time, and on a hard axle the first spin-up's
shaft identification (loadsim.shaft_identification). Wait: its duration.
"""

from __future__ import annotations

import functools
import math

from trackbench.contracts.plans import Plan, Step
from trackbench.loadsim.pairs import AxleLayout
from trackbench.loadsim.plant import Bench
from trackbench.loadsim.shaft_identification import duration_s
from trackbench.physics.brakes import RPM_PER_RAD_S, BrakeSystem
from trackbench.physics.parameters import Road, Vehicle
from trackbench.physics.simulation import PressureProfile, simulate_stop
from trackbench.physics.validation import ParameterError
from trackbench.worker.spin_up import SPEED_LOOP_BANDWIDTH_RAD_S


def step_estimates_s(
    plan: Plan, vehicle: Vehicle, brakes: BrakeSystem, bench: Bench, axle: AxleLayout = "rigid"
) -> list[float]:
    """An expected duration per step, in plan order."""
    estimates: list[float] = []
    speed_rpm = 0.0
    identify = axle == "rigid"  # the first spin-up identifies the shaft
    for step in plan.steps:
        if step.kind == "spin_up":
            extra = duration_s(bench.period_s) if identify else 0.0
            estimates.append(_spin_up_s(bench, speed_rpm, step) + extra)
            speed_rpm, identify = step.speed_rpm, False
        elif step.kind == "brake":
            estimates.append(_stop_s(vehicle, brakes, step.road, step.pressure_mpa, speed_rpm))
            speed_rpm = step.until_rpm
        else:
            estimates.append(step.duration_s)
    return estimates


def _spin_up_s(bench: Bench, from_rpm: float, step: Step) -> float:
    inertia = bench.inertia((True,) * len(bench.flywheels_kgm2))
    torque, bandwidth = bench.motor.torque_limit_nm, SPEED_LOOP_BANDWIDTH_RAD_S
    error = abs(step.speed_rpm - from_rpm) / RPM_PER_RAD_S
    saturated_error = torque / (inertia * bandwidth)
    saturated_s = max(error - saturated_error, 0.0) * inertia / torque
    tolerance = step.tolerance_rpm / RPM_PER_RAD_S
    decay_s = math.log(max(min(error, saturated_error) / tolerance, 1.0)) / bandwidth
    return saturated_s + decay_s + step.settle_s


@functools.lru_cache(maxsize=256)  # ≈ 65 ms a stop; a plan repeats its stops
def _stop_s(
    vehicle: Vehicle, brakes: BrakeSystem, road: Road, pressure: float, rpm: float
) -> float:
    speed_mps = rpm / RPM_PER_RAD_S / vehicle.reducer_ratio * vehicle.wheel_radius_m
    if speed_mps <= 0.0:
        return 0.0
    try:
        run = simulate_stop(vehicle, road, brakes, PressureProfile.constant(pressure), speed_mps)
    except ParameterError:
        return 0.0
    return float(run.t_s[-1])


def remaining_s(estimates: list[float], step_index: int, step_elapsed_s: float) -> float:
    """Time left: the rest of the current step's estimate, then every later step's."""
    if step_index < 0 or step_index >= len(estimates):
        return 0.0 if step_index >= len(estimates) else sum(estimates)
    current = max(estimates[step_index] - step_elapsed_s, 0.0)
    return current + sum(estimates[step_index + 1 :])
