"""The turn path's statements, run on the DB-API cursor under a SQLAlchemy connection.

A turn issues a handful of fixed statements. Building, caching and executing them
through SQLAlchemy Core costs more than the interpreter's turn, so the hot path
sends fixed SQL straight to the driver (``sqlite3`` or psycopg 3) while SQLAlchemy
still owns the connection and its transaction (``BEGIN IMMEDIATE`` and the writer lock
on SQLite come from its ``begin`` event). Values are written exactly as SQLAlchemy's
column types would write them, so every other reader sees the same rows.
"""

from __future__ import annotations

import contextlib
import json
import re
from contextlib import AbstractContextManager
from datetime import UTC, datetime
from typing import Any, Protocol

import orjson
from sqlalchemy import Connection

from server.db.policies import parse_ref

Params = dict[str, Any]


class Cursors(Protocol):
    """A connection that hands out DB-API cursors itself (``server.db.inline``)."""

    def cursor(self) -> Any: ...


Conn = Connection | Cursors
"""Where a statement runs: a SQLAlchemy connection (its DB-API cursor) or the inline one."""


_encode = json.JSONEncoder(separators=(",", ":")).encode  # one encoder, not one per call


def dumps_state(value: Any) -> str:
    """A session state as the JSON text stored in its row."""
    return _dumps(value)


def _dumps(value: Any) -> str:
    """Compact JSON text. Encoding the state was ≈ 6% of a short turn with ``json``;
    orjson takes a tenth of that. It refuses integers past 64 bits, which DMPL values
    may hold (Python's integers), and those are left to ``json``; values have no NaN
    or infinity (§2.1: an operator that would make one is a runtime error)."""
    try:
        return orjson.dumps(value).decode()
    except orjson.JSONEncodeError:
        return _encode(value)


class HotSql:
    """Fixed statements for one dialect; ``:name`` placeholders in the source."""

    def __init__(self, postgres: bool) -> None:
        self.postgres = postgres

        def q(sql: str) -> str:
            return re.sub(r":(\w+)", r"%(\1)s", sql) if postgres else sql

        # On PostgreSQL the row is locked, and a statement's snapshot is taken before it
        # waits for the lock: the pending inputs are read by a second statement, after.
        pending = "SELECT MIN(id) FROM session_inputs WHERE session_id = :sid AND status = 'pending'"
        self._row = q(
            "SELECT status, turns, settled_seq, last_act_seq, policy_id, version, "
            "document_hash, last_event, ack_mode"
            + (" FROM sessions WHERE id = :sid FOR NO KEY UPDATE" if postgres
               else f", ({pending}) FROM sessions WHERE id = :sid")
        )
        self._oldest = q(pending)
        self._row_if_free = self._row + " SKIP LOCKED"
        # Whether nobody holds the order lock now, without keeping it (session-level: the
        # unlock is in the same statement, so it is never left held).
        self._order_free = q(
            "SELECT CASE WHEN pg_try_advisory_lock(:ns, hashtext(:sid)) "
            "THEN pg_advisory_unlock(:ns, hashtext(:sid)) ELSE false END")
        self._notify = q("SELECT pg_notify(:channel, :payload)")
        self._counters = q(
            "SELECT last_event, ack_mode, last_act_seq, settled_seq, status "
            "FROM sessions WHERE id = :sid"
        )
        self._input = q("SELECT id, text, intent FROM session_inputs WHERE id = :id")
        self._policy_head = q(
            "SELECT v.number, v.content_hash FROM policies p JOIN policy_versions v "
            "ON v.policy_id = p.id AND v.number = COALESCE(:version, p.latest_version) "
            "WHERE p.id = :pid"
        )
        self._document = q(
            "SELECT document FROM policy_versions WHERE policy_id = :pid AND number = :number"
        )
        self._insert_session = q(
            "INSERT INTO sessions (id, policy_id, version, document_hash, seed, state, status, "
            "sender, ack_mode, acked_seq, settled_seq, last_act_seq, turns, last_event, "
            "created_at, updated_at) VALUES (:id, :policy_id, :version, :document_hash, :seed, "
            ":state, :status, :sender, :ack_mode, 0, :settled_seq, :last_act_seq, 1, "
            ":last_event, :now, :now)"
        )
        self._state = q("SELECT state FROM sessions WHERE id = :sid")
        self._status = q("SELECT status FROM sessions WHERE id = :sid")
        self._order_lock = q("SELECT pg_advisory_xact_lock(:ns, hashtext(:sid))")
        self._pending_seqs = q(
            "SELECT seq FROM session_events WHERE session_id = :sid AND type = 'act' "
            "AND seq > :settled ORDER BY seq"
        )
        self._insert_input = q(
            "INSERT INTO session_inputs (session_id, text, intent, status, outcome, "
            "first_event, last_event, received_at, done_at) VALUES (:sid, :text, :intent, "
            ":status, :outcome, :first, :last, :received, :done) RETURNING id"
        )
        self._insert_input_as = q(
            "INSERT INTO session_inputs (id, session_id, text, intent, status, outcome, "
            "first_event, last_event, received_at, done_at) VALUES (:id, :sid, :text, "
            ":intent, :status, :outcome, :first, :last, :received, :done)"
        )
        self._next_input_id = "SELECT nextval(pg_get_serial_sequence('session_inputs', 'id'))"
        self._insert_events = q(
            "INSERT INTO session_events (session_id, id, input_id, type, seq, data, "
            "created_at) VALUES (:session_id, :id, :input_id, :type, :seq, :data, :created_at)"
        )
        self._update_session = q(
            "UPDATE sessions SET last_event = :last_event, updated_at = :now, "
            "last_act_seq = :last_act, settled_seq = :settled, status = :status, "
            "turns = :turns, state = COALESCE(:state, state) WHERE id = :sid"
        )
        self._policy_by_id = q("SELECT id, public FROM policies WHERE id = :ref")
        self._policy_by_name = q("SELECT id, public FROM policies WHERE name = :ref")
        self._sender_session = q(
            "SELECT id, status FROM sessions WHERE policy_id = :pid AND sender = :sender"
        )
        self._release_sender = q(
            "UPDATE sessions SET sender = NULL WHERE id = :sid AND status = 'ended'"
        )
        self._mark_done = q(
            "UPDATE session_inputs SET status = 'done', outcome = :outcome, done_at = :now, "
            "first_event = :first, last_event = :last WHERE id = :id"
        )

    # -- values ---------------------------------------------------------------------
    def stamp(self, t: datetime) -> Any:
        """``t`` (UTC) as the ``DateTime(timezone=True)`` columns store it."""
        # SQLAlchemy's SQLite DATETIME writes this text (no zone; readers add UTC).
        # (``isoformat`` writes the same text as ``strftime("%Y-%m-%d %H:%M:%S.%f")``, faster.)
        return t if self.postgres else t.replace(tzinfo=None).isoformat(" ", "microseconds")

    def now(self) -> Any:
        """The time now as stored; a turn's rows share one (``now=`` of the writers)."""
        return self.stamp(datetime.now(UTC))

    # -- statements -----------------------------------------------------------------
    @staticmethod
    def _cursor(conn: Conn) -> Any:
        if isinstance(conn, Connection):
            return conn.connection.dbapi_connection.cursor()  # type: ignore[union-attr]
        return conn.cursor()

    def row(self, conn: Conn, sid: str) -> tuple[Any, ...] | None:
        """``(status, turns, settled, last_act, policy_id, version, document_hash,
        last_event, ack_mode, oldest pending input id)``; locked on PostgreSQL, where the
        pending inputs are read after the lock, in the same round trip."""
        cur = self._cursor(conn)
        if not self.postgres:
            cur.execute(self._row, {"sid": sid})
            found = cur.fetchone()
            return None if found is None else tuple(found)
        oldest = self._cursor(conn)
        with self.pipeline(conn):
            cur.execute(self._row, {"sid": sid})
            oldest.execute(self._oldest, {"sid": sid})
        found = cur.fetchone()
        return None if found is None else (*found, oldest.fetchone()[0])

    def row_if_free(self, conn: Conn, sid: str, order_lock: int) -> tuple[Any, ...] | None:
        """PostgreSQL: ``row``, locked, followed by a new input id reserved for the
        session's next input, when the row is not locked elsewhere and no input of the
        session is being stored (nobody holds the advisory lock ``(order_lock, sid)``, which
        a store holds from before its id to its commit); ``None`` otherwise (or when there is
        no row). The id is reserved before the lock is looked at, so every input with a
        smaller id is committed by then, and visible to the pending-input read after it.
        One round trip, and it never waits."""
        cur, new_id, free, oldest = (self._cursor(conn) for _ in range(4))
        with self.pipeline(conn):
            cur.execute(self._row_if_free, {"sid": sid})
            new_id.execute(self._next_input_id)
            free.execute(self._order_free, {"ns": order_lock, "sid": sid})
            oldest.execute(self._oldest, {"sid": sid})
        found = cur.fetchone()
        if found is None or not free.fetchone()[0]:
            return None
        return (*found, oldest.fetchone()[0], int(new_id.fetchone()[0]))

    def counters(self, conn: Conn, sid: str) -> tuple[Any, ...] | None:
        """``(last_event, ack_mode, last_act, settled, status)``."""
        cur = self._cursor(conn)
        cur.execute(self._counters, {"sid": sid})
        found = cur.fetchone()
        return None if found is None else tuple(found)

    def input(self, conn: Conn, input_id: int) -> tuple[int, str | None, str | None]:
        """``(id, text, intent)`` of a stored input."""
        cur = self._cursor(conn)
        cur.execute(self._input, {"id": input_id})
        found = cur.fetchone()
        return int(found[0]), found[1], found[2]

    def policy_head(self, conn: Conn, policy_id: int,
                    version: int | None) -> tuple[int, str] | None:
        """``(version number, content hash)``: ``version``, or the latest one."""
        cur = self._cursor(conn)
        cur.execute(self._policy_head, {"pid": policy_id, "version": version})
        found = cur.fetchone()
        return None if found is None else (int(found[0]), str(found[1]))

    def policy_ref(self, conn: Conn, ref: str) -> tuple[int, bool] | None:
        """``(id, public)`` of the policy ``ref`` names: its id when all digits, else its
        name (as ``server.db.policies.find``)."""
        named = parse_ref(ref)
        if named is None:
            return None
        cur = self._cursor(conn)
        if isinstance(named, int):
            cur.execute(self._policy_by_id, {"ref": named})
        else:
            cur.execute(self._policy_by_name, {"ref": named})
        found = cur.fetchone()
        return None if found is None else (int(found[0]), bool(found[1]))

    def sender_session(self, conn: Conn, policy_id: int,
                       sender: str) -> tuple[str, str] | None:
        """``(session id, status)`` of the session holding ``sender`` for the policy."""
        cur = self._cursor(conn)
        cur.execute(self._sender_session, {"pid": policy_id, "sender": sender})
        found = cur.fetchone()
        return None if found is None else (str(found[0]), str(found[1]))

    def release_sender(self, conn: Conn, session_id: str) -> None:
        """An ended session gives up its sender, so that a new session can take it."""
        self._cursor(conn).execute(self._release_sender, {"sid": session_id})

    def document(self, conn: Conn, policy_id: int, number: int) -> Any:
        cur = self._cursor(conn)
        cur.execute(self._document, {"pid": policy_id, "number": number})
        value = cur.fetchone()[0]
        return json.loads(value) if isinstance(value, str) else value

    def insert_session(self, conn: Conn, row: Params) -> None:
        """A new session row (``turns`` 1, nothing acknowledged) from ``row``'s values."""
        self._cursor(conn).execute(self._insert_session, {
            **row, "state": row["state"] if isinstance(row["state"], str) else _dumps(row["state"]),
            "now": self.now()})

    def state(self, conn: Conn, sid: str) -> Any:
        cur = self._cursor(conn)
        cur.execute(self._state, {"sid": sid})
        found = cur.fetchone()
        value = None if found is None else found[0]
        return json.loads(value) if isinstance(value, str) else value

    def pending_seqs(self, conn: Conn, sid: str, settled: int) -> list[int]:
        cur = self._cursor(conn)
        cur.execute(self._pending_seqs, {"sid": sid, "settled": settled})
        return [int(r[0]) for r in cur.fetchall() if r[0] is not None]

    def insert_input(self, conn: Conn, sid: str, text: str | None, intent: str | None,
                     received: Any, outcome: str | None = None, first: int | None = None,
                     last: int | None = None, now: Any = None,
                     input_id: int | None = None) -> int:
        """A new input: ``pending``, or already ``done`` (at ``now``) with its ``outcome``;
        its id, which ``input_id`` gives when it was reserved (then nothing is read back,
        so that the insert can be pipelined)."""
        cur = self._cursor(conn)
        done = outcome is not None
        params = {
            "sid": sid, "text": text, "intent": intent,
            "status": "done" if done else "pending", "outcome": outcome,
            "first": first, "last": last, "received": received,
            "done": (now or self.now()) if done else None,
        }
        if input_id is not None:
            cur.execute(self._insert_input_as, {**params, "id": input_id})
            return input_id
        cur.execute(self._insert_input, params)
        return int(cur.fetchone()[0])

    def locked_status(self, conn: Conn, sid: str, lock: int | None) -> str | None:
        """The session's status (``None``: no such session), after taking the advisory
        lock ``(lock, sid)`` when given (PostgreSQL), in one round trip."""
        cur = self._cursor(conn)
        with self.pipeline(conn):
            if lock is not None:
                self._cursor(conn).execute(self._order_lock, {"ns": lock, "sid": sid})
            cur.execute(self._status, {"sid": sid})
        found = cur.fetchone()
        return None if found is None else str(found[0])

    def insert_events(self, conn: Conn, rows: list[Params], now: Any = None) -> None:
        now = now or self.now()
        for r in rows:
            r["data"] = _dumps(r["data"])
            r["created_at"] = now
        self._cursor(conn).executemany(self._insert_events, rows)

    def notify(self, conn: Conn, channel: str, payload: str) -> None:
        """``NOTIFY`` at commit (PostgreSQL), on the driver's cursor so that it can be
        pipelined with the turn's writes."""
        self._cursor(conn).execute(self._notify, {"channel": channel, "payload": payload})

    def pipeline(self, conn: Conn) -> AbstractContextManager[Any]:
        """On PostgreSQL, the statements sent inside go in one round trip (psycopg's
        pipeline mode: their errors are raised at the latest on leaving the block);
        elsewhere nothing changes."""
        if self.postgres and isinstance(conn, Connection):
            return conn.connection.dbapi_connection.pipeline()  # type: ignore[union-attr]
        return contextlib.nullcontext()

    def update_session(self, conn: Conn, sid: str, *, last_event: int, last_act: int,
                       settled: int, status: str, turns: int, state: Any,
                       now: Any = None) -> None:
        """The row after a turn; ``state`` ``None`` keeps the stored state (a ``str`` is
        already its JSON text)."""
        self._cursor(conn).execute(self._update_session, {
            "sid": sid, "last_event": last_event, "now": now or self.now(), "last_act": last_act,
            "settled": settled, "status": status, "turns": turns,
            "state": state if state is None or isinstance(state, str) else _dumps(state),
        })

    def mark_done(self, conn: Conn, input_id: int, outcome: str,
                  first: int | None, last: int | None, now: Any = None) -> None:
        self._cursor(conn).execute(self._mark_done, {
            "id": input_id, "outcome": outcome, "now": now or self.now(), "first": first,
            "last": last,
        })
