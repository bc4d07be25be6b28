"""A vehicle measurement imported as the reference: a stop scored against the measured vehicle
instead of the simulated one (`trackbench run --reference`)."""

from __future__ import annotations

import pytest

from tests.plans import SHORT
from trackbench.analysis.reference import BRAKE_COMMANDS, load_measurement, reference_stop
from trackbench.analysis.stops import analyse_run
from trackbench.contracts.channels import COLUMN
from trackbench.worker.run import dry_run
from trackbench.worker.settings import LoopSettings


def test_an_imported_vehicle_measurement_is_the_reference(tmp_path):
    result = dry_run(SHORT)
    (window,) = result.stops
    rows = result.data[window.first_sample : window.last_sample]
    settings = LoopSettings()
    simulated = reference_stop(
        settings,
        window.step.road,
        2.0,
        window.initial_speed_rpm,
        rows[:, [COLUMN[n] for n in BRAKE_COMMANDS]],
    )
    path = tmp_path / "vehicle.csv"
    lines = ["stop,t_s,speed_rpm_left,speed_rpm_right,brake_torque_nm_left,brake_torque_nm_right"]
    lines += [
        f"1,{k * 0.001},{a},{b},{c},{d}"
        for k, (a, b, c, d) in enumerate(
            zip(
                simulated.speed_rpm_left,
                simulated.speed_rpm_right,
                simulated.brake_torque_nm_left,
                simulated.brake_torque_nm_right,
                strict=True,
            )
        )
    ]
    path.write_text("\n".join(lines))
    measured = load_measurement(str(path), {1: (window.step.road, 2.0)}, 0.001)
    imported = analyse_run(result.data, result.stops, settings, measured)[0]
    own = analyse_run(result.data, result.stops, settings)[0]
    for channel in ("left_torque", "right_torque", "speed"):
        assert imported.e_max[channel] == pytest.approx(own.e_max[channel], rel=0.05, abs=2e-4)
    assert imported.e_max["chamber_torque"] is None  # no T_d column: no chamber comparison
