"""Synchronous storage steps of the runtime (called in worker threads)."""

from __future__ import annotations

from typing import Any

from sqlalchemy import Connection, delete, select
from sqlalchemy.orm import Session

from server.db.engine import Database
from server.db.hot import HotSql
from server.db.models import EVENTS, EventRow, InputRow, SessionRow, utcnow
from server.runtime.notify import CHANNEL, announce_log, input_notice

Entry = dict[str, Any]
Conn = Session | Connection  # the turn path runs on Core connections


class SessionGone(Exception):
    """The session does not exist (never did, or was deleted meanwhile)."""


class SessionEnded(Exception):
    """The session has ended; it takes no more input."""


def entry_json(e: EventRow) -> Entry:
    out: Entry = {"id": e.id, "type": e.type, **e.data}
    if e.input_id is not None:
        out["input_id"] = e.input_id
    return out


def number_entries(
    session_id: str, entries: list[Entry], last_event: int, input_id: int | None
) -> list[dict[str, Any]]:
    """Number ``entries`` after ``last_event``; the rows to insert into the log."""
    rows: list[dict[str, Any]] = []
    now = utcnow()
    n = last_event
    for entry in entries:
        n += 1
        entry["id"] = n
        if input_id is not None:
            entry.setdefault("input_id", input_id)
        data = {k: v for k, v in entry.items() if k not in ("id", "type", "input_id")}
        seq = entry.get("seq") if entry["type"] == "act" else None
        rows.append({"session_id": session_id, "id": n, "input_id": input_id,
                     "type": entry["type"], "seq": seq, "data": data, "created_at": now})
    return rows


def append_entries(s: Session, row: SessionRow, entries: list[Entry], input_id: int | None) -> None:
    """Number ``entries`` after the row's last event and add them to the log."""
    rows = number_entries(row.id, entries, row.last_event, input_id)
    if rows:
        s.execute(EVENTS.insert(), rows)
        row.last_event = rows[-1]["id"]


# Namespace of the per-session advisory locks that order input ids (see ``store_input``).
INPUT_ORDER_LOCK = 0x646D706C  # "dmpl"


def insert_input(db: Database, session_id: str, text: str | None, intent: str | None,
                 input_id: int | None = None) -> int:
    """Record an input as received (before processing) and return its id (``input_id``
    when one was reserved for it)."""
    with db.write_conn() as s, s.begin():
        return store_input(s, db.hot, session_id, text, intent, input_id)


def store_input(s: Connection, hot: HotSql, session_id: str, text: str | None,
                intent: str | None, input_id: int | None = None) -> int:
    """Insert a pending input in ``s``'s open transaction and return its id.

    Turns run a session's inputs in id order, taking the oldest pending one they can
    see. A sequence hands out ids before commit, so two processes storing inputs of one
    session could commit them in the other order and a turn could run the younger
    first. On PostgreSQL the insert therefore waits for a per-session lock held until
    commit: a session's ids are committed in id order. (SQLite has one writer.) The one
    exception is an id that a fresh turn reserved (``input_id``): that turn holds the
    session's row lock until its input is committed, so no turn sees the younger ones
    before it.
    On PostgreSQL the other processes are told of the input at commit (barge-in), and
    the statements go in three round trips: the lock with the status, the insert, and
    the notice with the commit (``s``'s, when the caller's block ends).
    """
    status = hot.locked_status(s, session_id, INPUT_ORDER_LOCK if hot.postgres else None)
    if status is None:
        raise SessionGone(session_id)
    if status == "ended":
        raise SessionEnded(session_id)
    new_id = hot.insert_input(s, session_id, text, intent, hot.stamp(utcnow()),
                              input_id=input_id)
    if hot.postgres:
        hot.notify(s, CHANNEL, input_notice(session_id, new_id))
    return new_id


def pending_seqs(s: Conn, session_id: str, settled: int) -> list[int]:
    """Seqs of acts after ``settled``: emitted but not acknowledged, cancelled or delivered."""
    rows = s.scalars(
        select(EventRow.seq)
        .where(EventRow.session_id == session_id, EventRow.type == "act",
               EventRow.seq > settled)
        .order_by(EventRow.seq)
    )
    return [int(x) for x in rows if x is not None]


def events_of_input(db: Database, session_id: str, input_id: int) -> tuple[InputRow, list[Entry]]:
    with db.read() as s:
        inp = s.get(InputRow, input_id)
        if inp is None or inp.session_id != session_id:
            raise SessionGone(session_id)
        rows = s.scalars(
            select(EventRow)
            .where(EventRow.session_id == session_id, EventRow.input_id == input_id)
            .order_by(EventRow.id)
        )
        return inp, [entry_json(e) for e in rows]


def pending_sessions(db: Database) -> dict[str, list[int]]:
    """Session id → ids of its inputs that were received and never processed."""
    with db.read() as s:
        rows = s.execute(
            select(InputRow.session_id, InputRow.id)
            .where(InputRow.status == "pending")
            .order_by(InputRow.id)
        )
        out: dict[str, list[int]] = {}
        for sid, iid in rows:
            out.setdefault(sid, []).append(iid)
        return out


def acknowledge(db: Database, session_id: str, seq: int) -> tuple[Entry | None, int]:
    """Record that the client realised acts up to ``seq``; ``(log entry or None, acked)``."""
    with db.write() as s, s.begin():
        row = s.scalars(
            select(SessionRow).where(SessionRow.id == session_id).with_for_update()
        ).first()
        if row is None:
            raise SessionGone(session_id)
        if seq > row.last_act_seq:
            raise ValueError(f"no act with seq {seq} yet (the last is {row.last_act_seq})")
        if seq <= row.acked_seq:
            return None, row.acked_seq
        row.ack_mode = True
        row.acked_seq = seq
        row.settled_seq = max(row.settled_seq, seq)
        entry: Entry = {"type": "ack", "seq": seq}
        append_entries(s, row, [entry], None)
        if db.postgres:
            announce_log(s, session_id, row.last_event)
        return entry, seq


def delete_session(db: Database, session_id: str) -> bool:
    with db.write() as s, s.begin():
        s.execute(delete(EventRow).where(EventRow.session_id == session_id))
        s.execute(delete(InputRow).where(InputRow.session_id == session_id))
        gone = s.execute(delete(SessionRow).where(SessionRow.id == session_id))
        if db.postgres:
            announce_log(s, session_id, 0)  # other processes end their streams
        return bool(getattr(gone, "rowcount", 0))


def entries_after(db: Database, session_id: str, after: int,
                  page: int = 10_000) -> list[Entry] | None:
    """The log entries after ``after``, in id order, as they were published (no
    delivery state); ``None`` when the session is gone."""
    out: list[Entry] = []
    with db.read() as s:
        if s.get(SessionRow, session_id) is None:
            return None
        while True:
            rows = list(s.scalars(
                select(EventRow)
                .where(EventRow.session_id == session_id, EventRow.id > after)
                .order_by(EventRow.id)
                .limit(page)
            ))
            out.extend(entry_json(e) for e in rows)
            if len(rows) < page:
                return out
            after = rows[-1].id
