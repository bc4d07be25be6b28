"""Plan versions (issue 18, the plan editor): every save of a plan is a new version, the old ones
kept to read and diff; each plan stored before this becomes its own version 1.

Revision ID: 0008
Revises: 0007
Create Date: 2026-12-17
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0008"
down_revision = "0007"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "plan_versions",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("plan_id", sa.Integer(), sa.ForeignKey("plans.id"), nullable=False),
        sa.Column("version", sa.Integer(), nullable=False),
        sa.Column("body", sa.JSON(), nullable=False),
        sa.Column("created_by", sa.String(64), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id"),
        sa.UniqueConstraint("plan_id", "version"),
    )
    op.execute(
        "INSERT INTO plan_versions (plan_id, version, body, created_by, created_at) "
        "SELECT id, 1, body, created_by, created_at FROM plans"
    )


def downgrade() -> None:
    op.drop_table("plan_versions")
