"""an index of each session's pending inputs, for the check every turn makes

Revision ID: 0006_turn_pending_inputs_index
Revises: 0005_scale_transcript_rows
Create Date: 2026-12-20 20:00:00

Every turn asks for its session's oldest pending input. With only the index on
`session_id`, that read every input the session ever had: 8 µs per turn in a new
conversation, 170 µs once it had 200 inputs (measured on SQLite). A partial index holds only
the pending ones (an input is pending from its arrival to its turn's commit), so the answer
costs the same at any length, and inputs stored already done are never written to it.
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0006_turn_pending_inputs_index"
down_revision = "0005_scale_transcript_rows"
branch_labels = None
depends_on = None

PENDING = sa.text("status = 'pending'")


def upgrade() -> None:
    op.create_index("ix_session_inputs_pending", "session_inputs", ["session_id"],
                    sqlite_where=PENDING, postgresql_where=PENDING)


def downgrade() -> None:
    op.drop_index("ix_session_inputs_pending", table_name="session_inputs")
