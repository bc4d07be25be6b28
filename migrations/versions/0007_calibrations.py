"""Calibration records (issue 18): per bench and sensor, the certificate, who, the gain and
offset measured and the due date.

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-16
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0007"
down_revision = "0006"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "calibrations",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column("bench_id", sa.Integer(), sa.ForeignKey("benches.id"), nullable=False),
        sa.Column("sensor", sa.String(32), nullable=False),
        sa.Column("calibrated_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("due_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("certificate", sa.String(128), nullable=False),
        sa.Column("by", sa.String(64), nullable=False),
        sa.Column("gain", sa.Float(), nullable=False),
        sa.Column("offset", sa.Float(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
    )
    op.create_index(
        "ix_calibrations_sensor", "calibrations", ["bench_id", "sensor", "calibrated_at"]
    )


def downgrade() -> None:
    op.drop_index("ix_calibrations_sensor", "calibrations")
    op.drop_table("calibrations")
