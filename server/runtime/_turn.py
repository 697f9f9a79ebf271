"""One input's turn, in three steps run in a worker thread: begin, slices, commit.

The steps of one turn run one after another (never concurrently) and may run on
different threads. On PostgreSQL the turn holds its session's row lock
(``FOR NO KEY UPDATE``) from ``begin`` to ``commit``, so a turn for the same session
in another process waits behind it. On SQLite (one process) the state is read
without a lock and written in one short ``BEGIN IMMEDIATE`` transaction.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import Connection, select

import dmpl_core
from dmpl_core.errors import DmplError
from server._core import ProgramCache
from server.db import documents
from server.db.engine import Database
from server.db.models import EVENTS, SESSIONS, PolicyVersion, SessionRow, utcnow
from server.runtime._store import (
    Conn,
    Entry,
    SessionGone,
    events_of_input,
    mark_done,
    number_entries,
    oldest_pending,
    pending_seqs,
)

TRACE_TYPES = frozenset({"plan", "replan", "warning"})
RESPONSE_TYPES = frozenset({"act", "cancelled", "error", "diagnostic", "end"}) | TRACE_TYPES


def turn_entries(turn: Any) -> list[Entry]:
    """A slice's log entries: its events, then its plan explanations and warnings.

    The machine keeps events and trace apart, so their interleaving within one slice
    is not known; a slice's trace follows its events.
    """
    out = [dict(e) for e in turn.events]
    out.extend(dict(t) for t in turn.trace if t.get("type") in TRACE_TYPES)
    return out


@dataclass
class Loaded:
    """An interpreter session in memory and the row version it reflects."""

    session: Any
    turns: int


@dataclass(frozen=True)
class Arrived:
    """The input being processed (copied out of its row)."""

    id: int
    text: str | None
    intent: str | None


@dataclass
class TurnResult:
    input_id: int
    status: str
    outcome: str  # "done" | "interrupted" | "rejected"
    entries: list[Entry]  # everything appended to the log, numbered

    @property
    def events(self) -> list[Entry]:
        return [e for e in self.entries if e["type"] in RESPONSE_TYPES]


def core_error(exc: DmplError) -> Entry:
    return {
        "type": "error",
        "code": getattr(exc, "code", "internal"),
        "pointer": getattr(exc, "pointer", None),
        "message": getattr(exc, "message", str(exc)),
    }


def load_program(
    s: Conn, programs: ProgramCache, policy_id: int | None, version: int | None,
    document_hash: str | None = None,
) -> Any:
    """The compiled program of a session: its policy version, or its draft document."""
    if document_hash is not None:
        cached = programs.peek(document_hash)
        if cached is not None:
            return cached
        document = documents.get(s, document_hash)
        if document is None:
            raise SessionGone(f"document {document_hash}")
        return programs.get(document_hash, document)
    found = s.execute(
        select(PolicyVersion.content_hash, PolicyVersion.document).where(
            PolicyVersion.policy_id == policy_id, PolicyVersion.number == version
        )
    ).first()
    if found is None:
        raise SessionGone(f"policy {policy_id} version {version}")
    return programs.get(found[0], found[1])


_ROW = (SessionRow.status, SessionRow.turns, SessionRow.settled_seq, SessionRow.last_act_seq,
        SessionRow.policy_id, SessionRow.version, SessionRow.document_hash)


@dataclass
class TurnWork:
    """Processes the oldest pending input of a session up to ``target``."""

    db: Database
    programs: ProgramCache
    session_id: str
    target: int
    cache: Loaded | None
    recovered: set[int] = field(default_factory=set)
    slice_ms: float = 20.0

    result: TurnResult | None = None
    _s: Connection | None = None
    _input: Arrived | None = None
    _entries: list[Entry] = field(default_factory=list)
    _cancelled: list[int] = field(default_factory=list)
    _started = False
    _rejected = False
    _turn_status = ""

    # -- step 1 -------------------------------------------------------------
    def begin(self) -> bool:
        """Lock and load; ``True`` when the result is already known (nothing to run)."""
        s = self.db.write_conn() if self.db.postgres else self.db.read_conn()
        try:
            query = select(*_ROW).where(SessionRow.id == self.session_id)
            if self.db.postgres:
                s.begin()
                query = query.with_for_update(key_share=True)
            row = s.execute(query).first()
            if row is None:
                raise SessionGone(self.session_id)
            status, turns, settled, last_act, policy_id, version, document_hash = row
            inp = oldest_pending(s, self.session_id, self.target)
            if inp is None:
                # Processed meanwhile (by another server process): report it from the log.
                self._close(s)
                done, entries = events_of_input(self.db, self.session_id, self.target)
                self.result = TurnResult(done.id, status, done.outcome or "done", entries)
                return True
            self._input = Arrived(*inp)
            if self.cache is None or self.cache.turns != turns:
                program = load_program(s, self.programs, policy_id, version, document_hash)
                state = s.scalar(select(SessionRow.state).where(SessionRow.id == self.session_id))
                self.cache = Loaded(dmpl_core.Session.from_state(program, state or {}), turns)
            if self._input.id in self.recovered:
                self._entries.append({
                    "type": "recovered",
                    "input_id": self._input.id,
                    "message": "the server stopped before this input's turn completed; "
                    "it was run again from the last completed turn",
                })
            self._entries.append({"type": "input", "input_id": self._input.id,
                                  "text": self._input.text, "intent": self._input.intent})
            if status == "ended":
                self._entries.append({"type": "error", "code": "session_ended", "pointer": None,
                                      "message": "the session has ended; input ignored"})
                self._turn_status = "ended"
                self._rejected = True
            elif last_act > settled:
                self._cancelled = pending_seqs(s, self.session_id, settled)
        except BaseException:
            self._close(s)
            raise
        if self.db.postgres:
            self._s = s
        else:
            self._close(s)
        return False

    def step(self, stop: Callable[[], bool]) -> TurnResult | None:
        """Begin (first call), run one slice, and commit when the turn finished.

        One call is one hop to a worker thread; ``None`` means the turn is still
        running (stopped by ``stop`` or at the end of its slice).
        """
        if self._input is None and self.begin():
            return self.result
        if self.run_slice(stop) == "running":
            return None
        return self.commit("done")

    # -- step 2 -------------------------------------------------------------
    def run_slice(self, stop: Callable[[], bool]) -> str:
        """Drive the machine for about ``slice_ms``; the session's status afterwards."""
        assert self.cache is not None and self._input is not None
        if self._rejected:
            return self._turn_status
        deadline = time.monotonic() + self.slice_ms / 1000.0

        def should_stop() -> bool:
            return stop() or time.monotonic() > deadline

        session = self.cache.session
        try:
            if self._started:
                turn = session.resume(should_stop=should_stop)
            else:
                self._started = True
                turn = self._first_call(session, should_stop)
            self._entries.extend(turn_entries(turn))
            self._turn_status = str(turn.status)
        except DmplError as exc:
            self._entries.append(core_error(exc))
            self._turn_status = str(session.status)
        return self._turn_status

    def _first_call(self, session: Any, should_stop: Callable[[], bool]) -> Any:
        inp = self._input
        assert inp is not None
        # Undelivered acts are cancelled by the machine, which then re-plans (§5.5).
        return session.input(text=inp.text, intent=inp.intent, cancelled=self._cancelled,
                             should_stop=should_stop)

    # -- step 3 -------------------------------------------------------------
    def commit(self, outcome: str) -> TurnResult:
        assert self._input is not None and self.cache is not None
        outcome = "rejected" if self._rejected else outcome
        closing = {"type": "turn", "input_id": self._input.id, "status": self._turn_status,
                   "outcome": outcome}
        entries = [*self._entries, closing]
        s = self._s if self._s is not None else self.db.write_conn()
        try:
            if self._s is None:
                s.begin()
            row = s.execute(
                select(SessionRow.last_event, SessionRow.ack_mode, SessionRow.last_act_seq,
                       SessionRow.settled_seq, SessionRow.status)
                .where(SessionRow.id == self.session_id)
            ).first()
            if row is None:
                raise SessionGone(self.session_id)
            last_event, ack_mode, last_act, settled, status = row
            rows = number_entries(self.session_id, entries, last_event, self._input.id)
            s.execute(EVENTS.insert(), rows)
            cancelled = [q for e in entries if e["type"] == "cancelled" for q in e["seqs"]]
            acts = [int(e["seq"]) for e in entries if e["type"] == "act"]
            values: dict[str, Any] = {"last_event": rows[-1]["id"], "updated_at": utcnow()}
            turns = self.cache.turns
            if outcome != "rejected":
                session = self.cache.session
                status = str(session.status)
                turns += 1
                values.update(state=session.to_state(), status=status, turns=turns)
            last_act = max(last_act, *acts) if acts else last_act
            settled = max(settled, *cancelled) if cancelled else settled
            if not ack_mode and status != "running":
                settled = max(settled, last_act)
            values.update(last_act_seq=last_act, settled_seq=settled)
            s.execute(SESSIONS.update().where(SESSIONS.c.id == self.session_id).values(**values))
            mark_done(s, self._input.id, outcome, entries)
            s.commit()
            self.cache.turns = turns
        except BaseException:
            self.cache = None  # memory may be ahead of the database now
            s.rollback()
            raise
        finally:
            s.close()
            self._s = None
        self.result = TurnResult(self._input.id, status, outcome, entries)
        return self.result

    def abort(self) -> None:
        """Give up the turn without writing (memory is discarded)."""
        self.cache = None
        if self._s is not None:
            self._close(self._s)
            self._s = None

    @staticmethod
    def _close(s: Connection) -> None:
        s.rollback()
        s.close()
