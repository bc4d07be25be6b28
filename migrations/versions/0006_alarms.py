"""Alarm records (issue 18): each alarm of a run with its channel, value, limit, start, end and
acknowledgement; a critical one unacknowledged holds its bench's next launch.

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-16
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0006"
down_revision = "0005"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "alarms",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column("bench_id", sa.Integer(), sa.ForeignKey("benches.id"), nullable=False),
        sa.Column(
            "run_id", sa.Integer(), sa.ForeignKey("runs.id", ondelete="CASCADE"), nullable=False
        ),
        sa.Column("name", sa.String(32), nullable=False),
        sa.Column("channel", sa.String(64), nullable=False),
        sa.Column("level", sa.String(8), nullable=False),
        sa.Column("value", sa.Float(), nullable=True),
        sa.Column("bound", sa.Float(), nullable=False),
        sa.Column("unit", sa.String(16), nullable=False),
        sa.Column("start_t_s", sa.Float(), nullable=False),
        sa.Column("end_t_s", sa.Float(), nullable=True),
        sa.Column("started_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("ended_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("acked_by", sa.String(64), nullable=True),
        sa.Column("acked_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("ack_comment", sa.Text(), nullable=False),
    )
    op.create_index("ix_alarms_bench_started", "alarms", ["bench_id", "started_at"])
    op.create_index("ix_alarms_run", "alarms", ["run_id", "start_t_s"])


def downgrade() -> None:
    op.drop_index("ix_alarms_run", "alarms")
    op.drop_index("ix_alarms_bench_started", "alarms")
    op.drop_table("alarms")
