"""One period's recorded row: the bench's measurements, the loop's commands and, while the load
simulation drives the motors, its model (target speeds, T_d, R), in the units of the channel
table (contracts/channels.py). The loop (worker/loop.py) hands it to the recorder.
"""

from __future__ import annotations

import math

from trackbench.contracts.channels import Sample
from trackbench.loadsim.pairs import Pair
from trackbench.physics.brakes import PA_PER_MPA, RPM_PER_RAD_S
from trackbench.worker.link import Commands, Measurements


def sample_row(
    t: float, step: int, m: Measurements, c: Commands, pair: Pair | None, loop_us: float
) -> Sample:
    """The row of period `t` in plan step `step`; `pair`: the load simulation while it runs (None:
    NaN in its channels); `loop_us`: the period's own work."""
    rpm = RPM_PER_RAD_S
    model = (math.nan,) * 4  # target speeds, T_d, R: only while the load simulation runs
    if pair is not None:
        model = (
            pair.target_speed_left * rpm,
            pair.target_speed_right * rpm,
            pair.transfer_torque_nm,
            pair.radius_m,
        )
    return Sample(
        t_s=t,
        step=step,
        speed_rpm_left=m.speed_rpm_left,
        speed_rpm_right=m.speed_rpm_right,
        target_rpm_left=model[0],
        target_rpm_right=model[1],
        brake_torque_nm_left=m.brake_torque_nm_left,
        brake_torque_nm_right=m.brake_torque_nm_right,
        chamber_torque_nm=m.chamber_torque_nm,
        transfer_torque_nm=model[2],
        radius_m=model[3],
        motor_cmd_nm_left=c.motor_torque_nm[0],
        motor_cmd_nm_right=c.motor_torque_nm[1],
        motor_torque_nm_left=m.motor_torque_nm_left,
        motor_torque_nm_right=m.motor_torque_nm_right,
        pressure_cmd_mpa_left=c.pressure_pa[0] / PA_PER_MPA,
        pressure_cmd_mpa_right=c.pressure_pa[1] / PA_PER_MPA,
        line_pressure_mpa_left=m.line_pressure_mpa_left,
        line_pressure_mpa_right=m.line_pressure_mpa_right,
        retarder_cmd_pct_left=100.0 * c.retarder_excitation[0],
        retarder_cmd_pct_right=100.0 * c.retarder_excitation[1],
        retarder_torque_nm_left=m.retarder_torque_nm_left,
        retarder_torque_nm_right=m.retarder_torque_nm_right,
        disc_temp_c_left=m.disc_temp_c_left,
        disc_temp_c_right=m.disc_temp_c_right,
        loop_us=loop_us,
    )
