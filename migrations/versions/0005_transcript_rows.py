"""a row per transcript: a set's transcripts leave its JSON column for the table `transcripts`

Revision ID: 0005_scale_transcript_rows
Revises: 0004_alloc_job_attempts
Create Date: 2026-12-20 17:30:00

A set's figures (count, turns, whether a system turn is labelled) are kept on the set, so that
listing sets reads no transcript. A stored set that is not a list of transcripts (written
before the upload checked it) keeps no rows and says why in `problem`. The sets are moved one
at a time, each set's transcripts written in batches.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

import sqlalchemy as sa
from alembic import op

revision = "0005_scale_transcript_rows"
down_revision = "0004_alloc_job_attempts"
branch_labels = None
depends_on = None

BATCH = 500
MAX_DEPTH = 100  # a document's nesting limit (server.stored_json), as the upload checks
UNREADABLE = "the stored set is not a list of transcripts"

_sets = sa.table("transcript_sets", sa.column("id", sa.Integer), sa.column("transcripts", sa.JSON),
                 sa.column("count", sa.Integer), sa.column("turns", sa.Integer),
                 sa.column("labelled", sa.Boolean), sa.column("problem", sa.Text))
_rows = sa.table("transcripts", sa.column("set_id", sa.Integer),
                 sa.column("position", sa.Integer), sa.column("data", sa.JSON))


def _too_deep(value: Any) -> bool:
    todo = [(value, 0)]
    while todo:
        v, depth = todo.pop()
        if isinstance(v, (list, dict)):
            if depth >= MAX_DEPTH:
                return True
            todo.extend((x, depth + 1) for x in (v if isinstance(v, list) else v.values()))
    return False


def _problem(data: Any) -> str | None:
    """Why a stored set cannot become rows (the read paths' checks before this migration)."""
    if isinstance(data, str):  # a JSON column some driver handed back as text
        try:
            data = json.loads(data)
        except ValueError:
            return UNREADABLE
    if not isinstance(data, list) or not all(
            isinstance(t, dict) and isinstance(t.get("turns", []), list)
            and all(isinstance(x, dict) for x in t.get("turns", [])) for t in data):
        return UNREADABLE
    return f"{UNREADABLE} (nested too deeply)" if _too_deep(data) else None


def _labelled(t: dict[str, Any]) -> bool:
    return any(x.get("speaker") == "system" and x.get("intent") not in (None, "custom")
               for x in t.get("turns", []))


def _batches(set_id: int, data: list[dict[str, Any]]) -> Iterator[list[dict[str, Any]]]:
    for start in range(0, len(data), BATCH):
        yield [{"set_id": set_id, "position": i, "data": t}
               for i, t in enumerate(data[start:start + BATCH], start)]


def upgrade() -> None:
    op.create_table(
        "transcripts",
        sa.Column("set_id", sa.Integer(), nullable=False),
        sa.Column("position", sa.Integer(), autoincrement=False, nullable=False),
        sa.Column("data", sa.JSON(), nullable=False),
        sa.ForeignKeyConstraint(["set_id"], ["transcript_sets.id"], ondelete="CASCADE",
                                name="fk_transcripts_set_id"),
        sa.PrimaryKeyConstraint("set_id", "position"),
    )
    with op.batch_alter_table("transcript_sets") as batch:
        batch.add_column(sa.Column("count", sa.Integer(), nullable=False, server_default="0"))
        batch.add_column(sa.Column("turns", sa.Integer(), nullable=False, server_default="0"))
        batch.add_column(sa.Column("labelled", sa.Boolean(), nullable=False,
                                   server_default=sa.false()))
        batch.add_column(sa.Column("problem", sa.Text(), nullable=True))
    conn = op.get_bind()
    ids = [r[0] for r in conn.execute(sa.select(_sets.c.id).order_by(_sets.c.id))]
    for set_id in ids:  # one set's JSON in memory at a time
        data = conn.execute(sa.select(_sets.c.transcripts).where(_sets.c.id == set_id)
                            ).scalar_one()
        why = _problem(data)
        if why is not None:
            conn.execute(_sets.update().where(_sets.c.id == set_id).values(problem=why))
            continue
        if isinstance(data, str):
            data = json.loads(data)
        for batch_rows in _batches(set_id, data):
            conn.execute(_rows.insert(), batch_rows)
        conn.execute(_sets.update().where(_sets.c.id == set_id).values(
            count=len(data), turns=sum(len(t.get("turns", [])) for t in data),
            labelled=any(_labelled(t) for t in data)))
    with op.batch_alter_table("transcript_sets") as batch:
        batch.drop_column("transcripts")


def downgrade() -> None:
    with op.batch_alter_table("transcript_sets") as batch:
        batch.add_column(sa.Column("transcripts", sa.JSON(), nullable=True))
    conn = op.get_bind()
    ids = [r[0] for r in conn.execute(sa.select(_sets.c.id).order_by(_sets.c.id))]
    for set_id in ids:  # an unreadable set comes back empty: its old value was not kept
        data = [r[0] for r in conn.execute(sa.select(_rows.c.data).where(_rows.c.set_id == set_id)
                                           .order_by(_rows.c.position))]
        conn.execute(_sets.update().where(_sets.c.id == set_id).values(transcripts=data))
    with op.batch_alter_table("transcript_sets") as batch:
        batch.alter_column("transcripts", existing_type=sa.JSON(), nullable=False)
        batch.drop_column("problem")
        batch.drop_column("labelled")
        batch.drop_column("turns")
        batch.drop_column("count")
    op.drop_table("transcripts")
