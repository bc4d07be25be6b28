"""Every verdict can fail, shown (issue 13): paper stops as dry runs against twins with known
defects; the figure each defect should move moves, the verdict fails where it should and holds
where the load simulation absorbs the defect. (The torque meter's delay: tests/worker/test_run.py,
through `trackbench run --twin-set`.) `make bench` runs the whole paper plan per defect."""

from __future__ import annotations

import functools

import pytest

from trackbench.analysis.stop_result import ACCEPTANCE_LIMIT, VERDICT_CHANNELS, StopResult
from trackbench.analysis.stops import analyse_run
from trackbench.bench.truth import TwinTruth
from trackbench.worker.plan import paper_plan, select_stops
from trackbench.worker.run import dry_run
from trackbench.worker.settings import LoopSettings

HOR3, LON3 = 3, 6  # the paper plan's 3 MPa stops on the horizontal and the longitudinal road
HOR1 = 1  # 1 MPa: the retarder brakes alone above 1000 rpm


@functools.cache
def stop(number: int, **changes: float) -> StopResult:
    """The stop's result against the default truth with `changes`."""
    settings = LoopSettings(twin=TwinTruth().with_changes(changes))
    result = dry_run(select_stops(paper_plan(), [number]), settings)
    (only,) = analyse_run(result.data, result.stops, settings, lag_s=result.link_lag_s)
    return only


def worst(result: StopResult) -> float:
    return max(result.e_max[c] or float("inf") for c in VERDICT_CHANNELS)


@pytest.mark.parametrize("number", [HOR1, HOR3, LON3])
def test_the_default_truth_passes_with_nothing_to_attribute(number: int) -> None:
    result = stop(number)
    assert result.verdict == "pass" and worst(result) < ACCEPTANCE_LIMIT
    assert result.attribution == ""
    assert result.fidelity is not None and result.fidelity.speed_e_max < 0.01  # type: ignore[operator]


def test_pads_ten_percent_strong_fail_and_the_report_points_at_the_brake_model() -> None:
    result = stop(HOR3, brake_mu_scale=1.1)
    assert result.verdict == "fail"
    assert result.e_max["left_torque"] == pytest.approx(0.10, abs=0.01)
    for side in ("left", "right"):
        assert result.brake_model[side] == pytest.approx(0.10, abs=0.015)
    assert "brake model's calibration" in result.attribution
    assert result.fidelity is not None and result.fidelity.speed_e_max < 0.01  # type: ignore[operator]


def test_a_slow_retarder_field_fails_where_the_retarder_brakes() -> None:
    """τ 80 ms against the model's 40 ms: the 1 MPa stop, braked by the retarder first."""
    result = stop(HOR1, retarder_time_constant_s=0.08)
    assert result.verdict == "fail" and result.e_max["left_torque"] > 0.1


@pytest.mark.parametrize("scale", [0.5, 2.0])
def test_a_shaft_unlike_its_datasheet_is_identified_and_moves_neither_chamber_nor_verdict(
    scale: float,
) -> None:
    """Both spindles follow one vehicle: the shaft carries only the sides' difference. The
    first spin-up identifies the shaft (issue 14), so the controller runs on the shaft the bench
    has: the chamber stays near the vehicle's own T_d (measured: 2.7 N·m RMS as built, 3.3 and
    2.3 N·m at ×0.5 and ×2; on the datasheet's k it was 5.6 and 3.8)."""
    base, changed = stop(LON3), stop(LON3, shaft_stiffness_scale=scale)
    assert changed.verdict == "pass"
    assert worst(changed) == pytest.approx(worst(base), abs=0.002)
    assert changed.fidelity is not None and base.fidelity is not None
    assert changed.fidelity.chamber_rms_nm < base.fidelity.chamber_rms_nm + 1.5  # type: ignore[operator]


def test_heavier_flywheels_show_in_the_rig_inertia_fit_not_in_the_verdict() -> None:
    """+5 % on the flywheels (90 % of the rig's J): the fit reads ≈ +4.5 %; the speed loop
    absorbs it, so the vehicle's inertia as the brakes felt it, and the verdict, hold."""
    base, heavy = stop(HOR3, flywheel_inertia_scale=1.0), stop(HOR3, flywheel_inertia_scale=1.05)
    assert heavy.fidelity is not None and base.fidelity is not None
    moved = heavy.fidelity.rig_inertia_error - base.fidelity.rig_inertia_error  # type: ignore[operator]
    assert moved == pytest.approx(0.05 * 87.5 / 97.5, abs=0.005)
    assert abs(heavy.fidelity.inertia_error) < 0.005  # type: ignore[arg-type]
    assert heavy.verdict == "pass"
