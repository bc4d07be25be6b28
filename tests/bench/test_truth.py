"""The twin's own truth (bench/truth.py): its bounds, its parsing, and that the twin applies each
deviation — checked against closed forms on a quiet twin — and receives it over the wire."""

from __future__ import annotations

import dataclasses

import pytest
from numpy.testing import assert_allclose

from trackbench.bench.truth import (
    FIELDS,
    TwinTruth,
    parse_twin_set,
    run_seed,
    split_seed,
    truth_of,
)
from trackbench.bench.twin_model import Axle, TwinModel, TwinParameters
from trackbench.loadsim.plant import Bench, Friction, Sensors
from trackbench.physics.brakes import BrakeSystem, fade
from trackbench.physics.validation import ParameterError
from trackbench.worker.link import in_process_bench

QUIET = Bench(friction=Friction(0.0, 0.0, 0.0), sensors=Sensors.ideal())
RAD_S_PER_RPM = 3.141592653589793 / 30.0


def twin(truth: TwinTruth, axle: str = "independent") -> TwinModel:
    return TwinModel(TwinParameters(bench=QUIET, axle=Axle(mode=axle), truth=truth))  # type: ignore[arg-type]


def run(m: TwinModel, seconds: float) -> None:
    for _ in range(round(seconds / m.period_s)):
        m.step()


def test_the_nominal_truth_is_the_models_the_controllers_and_the_reference_use() -> None:
    brakes, nominal = BrakeSystem(), TwinTruth.nominal()
    assert nominal.pressure_dead_time_s == brakes.pressure_dead_time_s
    assert nominal.retarder_time_constant_s == brakes.retarder_time_constant_s
    assert (nominal.fade_onset_c, nominal.fade_per_100k) == (
        brakes.fade_onset_c,
        brakes.fade_per_100k,
    )
    assert nominal.mu_factor(100.0, 25.0) == 1.0 and nominal.mu_factor(10.0, 25.0) == 1.0
    built = TwinParameters(truth=nominal).as_built()
    assert built.bench == TwinParameters().bench and built.axle == Axle()


def test_the_default_truth_deviates_and_each_bound_is_checked() -> None:
    default, nominal = TwinTruth(), TwinTruth.nominal()
    assert [f for f in FIELDS if getattr(default, f) != getattr(nominal, f)]  # it deviates
    for name in FIELDS:
        with pytest.raises(ParameterError) as caught:
            default.with_changes({name: float("nan")})
        assert caught.value.field == f"twin.{name}"
    with pytest.raises(ParameterError, match=r"twin\.pad_mu"):
        default.with_changes({"pad_mu": 1.0})
    with pytest.raises(ParameterError, match="twin_truth"):
        truth_of("perfect", {})


def test_twin_set_is_parsed_with_the_seed_beside_the_truth() -> None:
    changes = parse_twin_set(["brake_mu_scale=1.1", " seed = 7"])
    assert changes == {"brake_mu_scale": 1.1, "seed": 7.0}
    assert split_seed(changes) == ({"brake_mu_scale": 1.1}, 7)
    assert split_seed({"brake_mu_scale": 1.1}) == ({"brake_mu_scale": 1.1}, None)
    for bad in (["brake_mu_scale"], ["brake_mu_scale=high"]):
        with pytest.raises(ParameterError):
            parse_twin_set(bad)
    for seed in (1.5, -1.0, 2.0**32):
        with pytest.raises(ParameterError, match=r"twin\.seed"):
            split_seed({"seed": seed})


def test_pad_friction_follows_its_scale_the_sliding_speed_and_the_fade() -> None:
    truth = TwinTruth.nominal().with_changes(
        {"brake_mu_scale": 1.1, "mu_speed_exponent": 0.1, "mu_reference_rpm": 500.0}
    )
    assert_allclose(truth.mu_factor(1000.0 * RAD_S_PER_RPM, 25.0), 1.1 * 2.0**0.1)
    assert_allclose(truth.mu_factor(10.0 * RAD_S_PER_RPM, 25.0), 1.1 * 0.1**0.1)  # held at 50 rpm
    assert_allclose(truth.mu_factor(500.0 * RAD_S_PER_RPM, 550.0), 1.1 * fade(450.0, 0.1, 550.0))
    assert fade(450.0, 0.1, 550.0) == pytest.approx(0.9)


def test_the_twin_applies_its_flywheels_and_its_drives_lag() -> None:
    """1000 N·m on a side 5 % heavier in its flywheels: ω = T·t/J with J = J0 + 1.05·ΣJ_FW."""
    m = twin(TwinTruth.nominal().with_changes({"flywheel_inertia_scale": 1.05}))
    m.commands.motor_enable, m.commands.motor_torque_nm = True, [1000.0, 1000.0]
    run(m, 1.0)
    inertia = QUIET.base_inertia_kgm2 + 1.05 * sum(QUIET.flywheels_kgm2)
    lag = m.params.bench.motor.lag_s
    assert_allclose(m.speeds_rad_s[0], 1000.0 * (1.0 - lag - m.period_s) / inertia, rtol=2e-3)


def test_the_torque_meter_reads_its_delay_late() -> None:
    late = twin(TwinTruth.nominal().with_changes({"torque_meter_delay_s": 0.01}))
    prompt = twin(TwinTruth.nominal())
    readings: list[tuple[float, float]] = []
    for m in (late, prompt):
        m.commands.pressure_pa = [2e6, 2e6]
    for _ in range(200):
        for m in (late, prompt):
            m.step()
        readings.append((late.sides[0].measured_torque, prompt.sides[0].measured_torque))
    assert readings[150][0] == pytest.approx(readings[140][1])


def test_the_valves_dead_time_delays_the_line_pressure() -> None:
    slow = twin(TwinTruth.nominal().with_changes({"pressure_dead_time_s": 0.03}))
    prompt = twin(TwinTruth.nominal())
    for m in (slow, prompt):
        m.commands.pressure_pa = [2e6, 2e6]
    pressures = []
    for _ in range(100):
        for m in (slow, prompt):
            m.step()
        pressures.append(
            (slow.sides[0].actuators.pressure_pa, prompt.sides[0].actuators.pressure_pa)
        )
    assert pressures[60][0] == pytest.approx(pressures[40][1])  # 20 ms later than the model's


def test_the_shaft_as_built_sets_the_axle() -> None:
    built = TwinParameters(
        truth=TwinTruth.nominal().with_changes(
            {"shaft_stiffness_scale": 0.5, "shaft_damping_scale": 2.0}
        )
    ).as_built()
    assert built.axle.stiffness_nm_rad == 0.5 * Axle().stiffness_nm_rad
    assert built.axle.damping_ratio == 2.0 * Axle().damping_ratio


def test_the_runs_truth_reaches_the_twin_over_the_wire() -> None:
    """TWIN_TRUTH frames before the lockstep restart: the restarted twin holds the run's truth,
    whatever it was built with."""
    truth = TwinTruth().with_changes({"brake_mu_scale": 1.23, "mu_reference_rpm": 1999.5})
    link, node = in_process_bench(0.001, 3, TwinModel(TwinParameters()), truth)
    got = node.model.truth
    for name in FIELDS:
        assert getattr(got, name) == pytest.approx(getattr(truth, name), abs=1e-6), name
    assert node.model.params.seed == 3
    assert dataclasses.replace(got, **{n: getattr(truth, n) for n in FIELDS}) == truth
    link.close()


def test_a_runs_seed_is_the_one_given_and_two_that_differ_are_refused():
    assert run_seed(7, None) == 7 and run_seed(0, 9) == 9 and run_seed(9, 9) == 9
    with pytest.raises(ParameterError, match=r"twin\.seed"):
        run_seed(3, 4)
