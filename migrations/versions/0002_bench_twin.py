"""Benches know whether they are the digital twin (only a twin runs on the lockstep clock) and
their link timeout (a safety setting of the bench, set by an admin); a run's verdict may read
"incomplete" or "no verdict" (contracts/verdict.py).

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-16
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("benches") as batch:
        batch.add_column(sa.Column("twin", sa.Boolean(), nullable=False, server_default=sa.false()))
        batch.add_column(
            sa.Column("link_timeout_s", sa.Float(), nullable=False, server_default="0.02")
        )
    with op.batch_alter_table("runs") as batch:
        batch.alter_column("verdict", type_=sa.String(16), existing_type=sa.String(8))


def downgrade() -> None:
    with op.batch_alter_table("runs") as batch:
        batch.alter_column("verdict", type_=sa.String(8), existing_type=sa.String(16))
    with op.batch_alter_table("benches") as batch:
        batch.drop_column("link_timeout_s")
        batch.drop_column("twin")
