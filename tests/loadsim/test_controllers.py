"""The four variants: Tustin PI, stability with motor lag and delay, closed-loop accuracy."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from trackbench.analysis.offline import summary
from trackbench.loadsim import (
    VARIANTS,
    Bench,
    BenchPlant,
    Friction,
    RunConfig,
    Sensors,
    SideLoop,
    VehicleWheel,
    WheelTarget,
    design,
    make_controller,
    simulate,
)
from trackbench.loadsim.controllers import TustinPI
from trackbench.loadsim.frequency import closed_loop_poles, speed_loop_margins
from trackbench.loadsim.tuning import small_time_constant, symmetric_optimum
from trackbench.physics import TABLE2_ROADS, Vehicle

J_VEH = Vehicle().spindle_equivalent_inertia


def test_tustin_pi_coefficients_are_kp_plus_minus_ki_ts_over_2():
    pi = TustinPI(kp=200.0, ki=5000.0, period_s=0.001)
    assert_allclose([pi.b0, pi.b1], [200.0 + 2.5, -(200.0 - 2.5)])
    outputs = [pi.step(e) for e in (1.0, 1.0, 0.0)]
    # u[k] = u[k−1] + b0·e[k] + b1·e[k−1]: a step gives Kp + Ki·Ts/2, then + Ki·Ts per period
    assert_allclose(outputs, [202.5, 207.5, 207.5 - 197.5])


def test_symmetric_optimum_gains_follow_the_rule():
    bench = Bench()
    t_sigma = small_time_constant(bench)
    assert_allclose(t_sigma, 0.002 + 0.0015)
    kp, ki = symmetric_optimum(97.5, t_sigma)
    assert_allclose([kp, kp / ki], [97.5 / (3 * t_sigma), 9 * t_sigma])


@pytest.mark.parametrize("inertia", [10.0, 85.0, 97.5])
@pytest.mark.parametrize("variant", VARIANTS)
def test_every_variant_is_stable_with_motor_lag_and_delay(variant, inertia):
    poles = closed_loop_poles(design(Bench(), inertia), variant)
    assert np.max(np.abs(poles)) < 0.98  # inside the unit circle with room to spare
    margin, crossover = speed_loop_margins(design(Bench(), inertia))
    assert_allclose([margin, crossover], [49.5, 98.3], atol=0.5)


@pytest.mark.parametrize("variant", VARIANTS)
def test_every_variant_stays_bounded_on_the_square_wave_without_flywheels(variant):
    run = simulate(RunConfig(input="square", variant=variant, flywheels="none"))
    error = run.omega_bench_rad_s - run.omega_vehicle_rad_s
    assert np.max(np.abs(error)) < 2.5  # rad/s, of ~90 rad/s: (a) reaches 1.7, (d) 0.1
    assert np.mean(np.abs(error[-1000:])) < 1.0  # and it does not grow
    assert np.max(np.abs(run.motor_torque_nm)) < Bench().motor.torque_limit_nm


def test_ideal_bench_emulates_the_analytic_stop():
    """The loop body on a bench of 85 kg·m² (no friction, resistances or noise, variant (d)),
    braked at a constant 2 kN·m from 100 rad/s: ω(t) = ω0 − T·t/J_eq, stop at J_eq·ω0/T, the
    brake's work ½·J_eq·ω0² — the vehicle's 101.56 kg·m², not the bench's."""
    vehicle = Vehicle(rolling_resistance=0.0, drag_coefficient=0.0)
    bench = Bench(friction=Friction(0.0, 0.0, 0.0), sensors=Sensors.ideal())
    h, w0, torque = bench.period_s, 100.0, 2000.0
    wheel = VehicleWheel(WheelTarget.of(vehicle, TABLE2_ROADS["horizontal"], 2), w0, h)
    loop = SideLoop(wheel, make_controller("d", design(bench, 85.0), w0))
    plant = BenchPlant(bench, 85.0, w0)
    speeds = []
    for _ in range(6000):
        brake = -torque if plant.speed > 0.0 else 0.0
        plant.sense(brake)
        speeds.append(plant.speed)
        plant.step(loop.step(plant.measured_torque, plant.measured_speed), brake)
    w = np.array(speeds)
    t = np.arange(w.size) * h
    stop = J_VEH * w0 / torque
    moving = t < stop
    assert_allclose(w[moving], w0 - torque * t[moving] / J_VEH, atol=0.02)  # rad/s
    assert_allclose(t[np.argmax(w == 0.0)], stop, atol=2 * h)
    # at rest the brake holds and the loop dithers by < 0.02 rad/s: integrate the stop only
    assert_allclose(torque * np.sum(w[moving]) * h, 0.5 * J_VEH * w0**2, rtol=2e-3)


@pytest.mark.parametrize("inputs", ["ramp", "square", "stop"])
def test_variant_d_beats_a_on_every_input(inputs):
    results = {}
    for variant in ("a", "d"):
        for flywheels in ("auto", "none"):
            if inputs == "stop" and flywheels == "none":
                continue  # without flywheels the stop needs more than the motor's 3 kN·m
            s = summary(simulate(RunConfig(input=inputs, variant=variant, flywheels=flywheels)))
            results[variant, flywheels] = s["speed_rms_error_rad_s"], s["speed_e_max"]
    for flywheels in ("auto", "none"):
        if ("a", flywheels) in results:
            rms_a, e_a = results["a", flywheels]
            rms_d, e_d = results["d", flywheels]
            assert rms_d < 0.8 * rms_a and e_d < e_a, (flywheels, results)


def test_bench_model_mismatch_is_corrected_by_the_pi():
    """(d) with the as-built bench 3 % heavier and friction doubled still tracks within 0.1 %."""
    config = RunConfig(
        input="stop", pressure_mpa=1.0, side=2, inertia_deviation=0.03, friction_factor=2.0
    )
    s = summary(simulate(config))
    assert s["speed_e_max"] < 1e-3 and abs(s["inertia_error"]) < 2e-3
