"""saved test conversations of a policy (the studio's "Save as test")

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-13 09:00:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "policy_tests",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("policy_id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("seed", sa.Integer(), nullable=False),
        sa.Column("conversation", sa.JSON(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(["policy_id"], ["policies.id"], ondelete="CASCADE",
                                name="fk_policy_tests_policy_id"),
        sa.PrimaryKeyConstraint("id"),
        # Also the index for listing one policy's tests.
        sa.UniqueConstraint("policy_id", "name", name="uq_policy_tests_policy_id_name"),
    )


def downgrade() -> None:
    op.drop_table("policy_tests")
