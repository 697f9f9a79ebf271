"""Read side of sessions: details and the log (synchronous; run in worker threads)."""

from __future__ import annotations

from typing import Any

from sqlalchemy import select

import dmpl_core
from server._core import ProgramCache
from server.db.engine import Database
from server.db.models import EventRow, Policy, SessionRow, iso
from server.runtime._store import SessionGone, entry_json, pending_seqs
from server.runtime._turn import load_program


def details(db: Database, programs: ProgramCache, session_id: str) -> dict[str, Any]:
    with db.read() as s:
        row = s.get(SessionRow, session_id)
        if row is None:
            raise SessionGone(session_id)
        program = load_program(s.connection(), db.hot, programs, row.policy_id, row.version,
                               row.document_hash)
        session = dmpl_core.Session.from_state(program, row.state)
        return {
            "id": row.id,
            "status": row.status,
            "policy_id": row.policy_id,
            "version": row.version,
            "draft": row.document_hash is not None,
            "document_hash": row.document_hash,
            "seed": row.seed,
            "variables": session.variables,
            "path": list(session.path),
            "ack_mode": row.ack_mode,
            "acked_seq": row.acked_seq,
            "last_act_seq": row.last_act_seq,
            "pending_seqs": pending_seqs(s, row.id, row.settled_seq),
            "turns": row.turns,
            "last_event": row.last_event,
            "sender": row.sender,
            "created_at": iso(row.created_at),
            "updated_at": iso(row.updated_at),
        }


def of_public_policy(db: Database, session_id: str) -> bool:
    """Whether the session runs a version of a ``public`` policy (a draft's never does)."""
    with db.read() as s:
        public = s.scalar(
            select(Policy.public).join(SessionRow, SessionRow.policy_id == Policy.id)
            .where(SessionRow.id == session_id)
        )
        return bool(public)


def events_after(db: Database, session_id: str, after: int, limit: int) -> dict[str, Any]:
    """Log entries with id > ``after``; acts carry their delivery state."""
    with db.read() as s:
        row = s.get(SessionRow, session_id)
        if row is None:
            raise SessionGone(session_id)
        rows = s.scalars(
            select(EventRow)
            .where(EventRow.session_id == session_id, EventRow.id > after)
            .order_by(EventRow.id)
            .limit(limit)
        )
        entries = [entry_json(e) for e in rows]
        cancelled: set[int] = set()
        for data in s.scalars(
            select(EventRow.data).where(
                EventRow.session_id == session_id, EventRow.type == "cancelled"
            )
        ):
            cancelled.update(int(q) for q in data.get("seqs", []))
        for e in entries:
            if e["type"] == "act":
                seq = int(e["seq"])
                e["delivery"] = (
                    "cancelled" if seq in cancelled
                    else "acknowledged" if seq <= row.acked_seq
                    else "delivered" if seq <= row.settled_seq
                    else "pending"
                )
        return {"events": entries, "last_event": row.last_event, "status": row.status}


def list_sessions(db: Database, policy_id: int | None, limit: int) -> list[dict[str, Any]]:
    with db.read() as s:
        q = select(SessionRow).order_by(SessionRow.created_at.desc()).limit(limit)
        if policy_id is not None:
            q = q.where(SessionRow.policy_id == policy_id)
        return [
            {"id": r.id, "status": r.status, "policy_id": r.policy_id, "version": r.version,
             "draft": r.document_hash is not None, "turns": r.turns,
             "updated_at": iso(r.updated_at)}
            for r in s.scalars(q)
        ]
