"""drafts (content-addressed documents) and synthesis job progress

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-12 08:30:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "documents",
        sa.Column("hash", sa.String(length=64), nullable=False),
        sa.Column("document", sa.JSON(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("hash"),
    )
    # A session runs a policy version or a draft document: either pair may be null.
    with op.batch_alter_table("sessions") as batch:
        batch.alter_column("policy_id", existing_type=sa.Integer(), nullable=True)
        batch.alter_column("version", existing_type=sa.Integer(), nullable=True)
        batch.add_column(sa.Column("document_hash", sa.String(length=64), nullable=True))
        batch.create_foreign_key("fk_sessions_document_hash", "documents", ["document_hash"],
                                 ["hash"])
    with op.batch_alter_table("synthesis_jobs") as batch:
        batch.add_column(sa.Column("progress", sa.Float(), nullable=False,
                                   server_default="0"))
        batch.add_column(sa.Column("best_costs", sa.JSON(), nullable=True))
        batch.add_column(sa.Column("message", sa.Text(), nullable=True))
        batch.add_column(sa.Column("cancel_requested", sa.Boolean(), nullable=False,
                                   server_default=sa.false()))
        # The server process that accepted the job (see server/jobs/runner.py).
        batch.add_column(sa.Column("owner", sa.BigInteger(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("synthesis_jobs") as batch:
        batch.drop_column("owner")
        batch.drop_column("cancel_requested")
        batch.drop_column("message")
        batch.drop_column("best_costs")
        batch.drop_column("progress")
    op.execute("DELETE FROM sessions WHERE policy_id IS NULL")
    with op.batch_alter_table("sessions") as batch:
        batch.drop_constraint("fk_sessions_document_hash", type_="foreignkey")
        batch.drop_column("document_hash")
        batch.alter_column("version", existing_type=sa.Integer(), nullable=False)
        batch.alter_column("policy_id", existing_type=sa.Integer(), nullable=False)
    op.drop_table("documents")
