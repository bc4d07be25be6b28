"""Chunks record the names of their channels (issue 16), so that a channel table reordered or
grown later reads every old chunk by name instead of mislabelling it by position. Existing rows
with the 26 channels of this migration's table get its names; a row of any other width keeps
none (no table of that width is known) and is refused when read, not mislabelled.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-16
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0004"
down_revision = "0003"
branch_labels = None
depends_on = None

# contracts.channels.CHANNELS at the time of this migration (copied: the table may change)
CHANNELS_0004 = (
    "t_s",
    "step",
    "speed_rpm_left",
    "speed_rpm_right",
    "target_rpm_left",
    "target_rpm_right",
    "brake_torque_nm_left",
    "brake_torque_nm_right",
    "chamber_torque_nm",
    "transfer_torque_nm",
    "radius_m",
    "motor_cmd_nm_left",
    "motor_cmd_nm_right",
    "motor_torque_nm_left",
    "motor_torque_nm_right",
    "pressure_cmd_mpa_left",
    "pressure_cmd_mpa_right",
    "line_pressure_mpa_left",
    "line_pressure_mpa_right",
    "retarder_cmd_pct_left",
    "retarder_cmd_pct_right",
    "retarder_torque_nm_left",
    "retarder_torque_nm_right",
    "disc_temp_c_left",
    "disc_temp_c_right",
    "loop_us",
)


def upgrade() -> None:
    with op.batch_alter_table("chunks") as batch:
        batch.add_column(sa.Column("channel_names", sa.Text(), nullable=True))
    chunks = sa.table(
        "chunks", sa.column("channels", sa.Integer), sa.column("channel_names", sa.Text)
    )
    op.execute(
        chunks.update()
        .where(chunks.c.channels == len(CHANNELS_0004))
        .values(channel_names=",".join(CHANNELS_0004))
    )


def downgrade() -> None:
    with op.batch_alter_table("chunks") as batch:
        batch.drop_column("channel_names")
