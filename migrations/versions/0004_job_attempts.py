"""synthesis jobs count their attempts: a job whose worker died is retried

Revision ID: 0004_alloc_job_attempts
Revises: 0003
Create Date: 2026-12-20 15:00:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0004_alloc_job_attempts"
down_revision = "0003"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("synthesis_jobs") as batch:
        batch.add_column(sa.Column("attempts", sa.Integer(), nullable=False, server_default="0"))


def downgrade() -> None:
    with op.batch_alter_table("synthesis_jobs") as batch:
        batch.drop_column("attempts")
