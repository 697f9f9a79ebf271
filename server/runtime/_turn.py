"""One input's turn, in three steps run in a worker thread: begin, slices, commit.

The steps of one turn run one after another (never concurrently) and may run on
different threads. On PostgreSQL the turn holds its session's row lock
(``FOR NO KEY UPDATE``) from ``begin`` to ``commit``, so a turn for the same session
in another process waits behind it. On SQLite (one process) the state is read
without a lock and written in one short ``BEGIN IMMEDIATE`` transaction.

An input that arrives at an idle session (``arrival``) is not stored on its own
first: it is inserted, already ``done``, in the transaction that commits its turn, so
it is durable exactly when the turn's effects are; only a turn that outlives its first
slice stores the input first. On PostgreSQL the turn reserves the input's id at its
start, when no input of the session is being stored, and holds the row lock throughout,
so ids still follow arrival across processes.
The statements are the fixed SQL of ``server.db.hot``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from sqlalchemy import Connection

import dmpl_core
from dmpl_core.errors import DmplError
from server._core import ProgramCache
from server.db import documents
from server.db.engine import Database
from server.db.hot import Conn, HotSql
from server.db.inline import InlineConnection
from server.runtime._state_cap import DEFAULT_MAX_STATE_BYTES, state_text
from server.runtime._store import (
    INPUT_ORDER_LOCK,
    Entry,
    SessionEnded,
    SessionGone,
    events_of_input,
    insert_input,
    number_entries,
)
from server.runtime.notify import LOG_CHANNEL, log_notice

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


def attach_reading(entries: list[Entry], turn: Any) -> None:
    """Put what the NLU understood of the input (the machine's ``nlu`` trace entry: intent,
    confidence, runner-up) on the turn's ``input`` entry, as ``understood``: the log and its
    streams carry it with the input it belongs to, and a turn's events stay its effects."""
    reading = next((t for t in turn.trace if t.get("type") == "nlu"), None)
    target = next((e for e in reversed(entries) if e["type"] == "input"), None)
    if reading is not None and target is not None:
        target["understood"] = {k: v for k, v in reading.items() if k not in ("type", "text")}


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


@dataclass(frozen=True)
class Fresh:
    """An input that has not been stored yet, and when it arrived."""

    text: str | None
    intent: str | None
    received: datetime


@dataclass
class TurnResult:
    input_id: int
    status: str
    outcome: str  # "done" | "interrupted" | "rejected"
    entries: list[Entry]  # everything appended to the log, numbered

    @property
    def events(self) -> list[Entry]:
        return [e for e in self.entries if e["type"] in RESPONSE_TYPES]

    @property
    def understood(self) -> Entry | None:
        """What the NLU made of the input (``None`` when it named its intent)."""
        found = next((e.get("understood") for e in self.entries if e["type"] == "input"), None)
        return found if isinstance(found, dict) else None


def core_error(exc: DmplError) -> Entry:
    return {
        "type": "error",
        "code": getattr(exc, "code", "internal"),
        "pointer": getattr(exc, "pointer", None),
        "message": getattr(exc, "message", str(exc)),
    }


def load_program(
    s: Conn, hot: HotSql, programs: ProgramCache, policy_id: int | None,
    version: int | None, document_hash: str | None = None, cached_only: bool = False,
) -> Any:
    """The compiled program of a session: its policy version, or its draft document.

    The document is read only when its program is not cached (a reload after idle
    unloading, or in another process, usually finds it compiled); with ``cached_only``
    the answer is then ``None`` instead."""
    if document_hash is not None:
        cached = programs.peek(document_hash)
        if cached is not None or cached_only:
            return cached
        assert isinstance(s, Connection)
        document = documents.get(s, document_hash)
        if document is None:
            raise SessionGone(f"document {document_hash}")
        return programs.get(document_hash, document)
    assert policy_id is not None and version is not None
    head = hot.policy_head(s, policy_id, version)
    if head is None:
        raise SessionGone(f"policy {policy_id} version {version}")
    number, digest = head
    cached = programs.peek(digest)
    if cached is not None or cached_only:
        return cached
    return programs.get(digest, hot.document(s, policy_id, number))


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
    arrival: Fresh | None = None  # an input to store with its turn (``target`` is 0)
    max_state_bytes: int = DEFAULT_MAX_STATE_BYTES

    result: TurnResult | None = None
    stored = False  # the input has its id (``target``): later arrivals may be stored
    _s: Connection | None = None
    _input: Arrived | None = None
    _entries: list[Entry] = field(default_factory=list)
    _cancelled: list[int] = field(default_factory=list)
    _counters: tuple[Any, ...] | None = None  # the locked row's, from ``begin``
    _reserved: int | None = None  # the arrival's id, reserved by ``_begin_fresh`` (PostgreSQL)
    _started = False
    _ran = False  # the machine finished the turn; only the commit is left
    _rejected = False
    _turn_status = ""

    # -- step 1 -------------------------------------------------------------
    def begin(self) -> bool:
        """Lock and load; ``True`` when the result is already known (nothing to run)."""
        db, hot = self.db, self.db.hot
        s = db.write_conn() if db.postgres else db.read_conn()
        try:
            if db.postgres:
                s.begin()
            row = hot.row(s, self.session_id)
            if row is None:
                raise SessionGone(self.session_id)
            status, turns, settled, last_act, policy_id, version, document_hash = row[:7]
            oldest = row[9]
            if db.postgres:  # locked until the commit: its counters cannot change meanwhile
                self._counters = (row[7], row[8], last_act, settled, status)
            if oldest is None or oldest > self.target:
                # Processed meanwhile (by another server process): report it from the log.
                self._close(s)
                done, entries = events_of_input(self.db, self.session_id, self.target)
                self.result = TurnResult(done.id, status, done.outcome or "done", entries)
                return True
            self._input = Arrived(*hot.input(s, oldest))
            self._load(s, turns, policy_id, version, document_hash)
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
                self._cancelled = hot.pending_seqs(s, self.session_id, settled)
        except BaseException:
            self._close(s)
            raise
        if self.db.postgres:
            self._s = s
        else:
            self._close(s)
        return False

    def _load(self, s: Conn, turns: int, policy_id: int | None, version: int | None,
              document_hash: str | None, cached_only: bool = False) -> bool:
        """Make the cached interpreter reflect the stored turn ``turns``; ``False`` when
        that needs a program compiled, and ``cached_only``."""
        if self.cache is None or self.cache.turns != turns:
            program = load_program(s, self.db.hot, self.programs, policy_id, version,
                                   document_hash, cached_only)
            if program is None:
                return False
            state = self.db.hot.state(s, self.session_id)
            self.cache = Loaded(dmpl_core.Session.from_state(program, state or {}), turns)
        return True

    def _begin_fresh(self, inline: InlineConnection | None = None) -> bool:
        """Begin an arrival's turn without storing it (no older input pending); ``False``
        when it cannot be, and nothing was done. On ``inline``, it also cannot be when
        the program is not compiled (compiling is not for the event loop).

        On PostgreSQL the turn's transaction starts here, holds the row lock until its
        commit, and reserves the input's id; it cannot be when the row is locked elsewhere
        or one of the session's inputs is being stored (``HotSql.row_if_free``): that
        process is running or storing one of them, and this input is stored first so that
        it can barge in over there (``remote_input``). An input another process stores
        meanwhile gets a larger id, and its turn waits for the row."""
        arrival = self.arrival
        assert arrival is not None
        db = self.db
        s: Connection | InlineConnection = inline or (
            db.write_conn() if db.postgres else db.read_conn())
        kept = False
        try:
            if db.postgres:
                assert isinstance(s, Connection)
                s.begin()
                row = db.hot.row_if_free(s, self.session_id, INPUT_ORDER_LOCK)
                if row is None:
                    return False  # (a session that is gone is reported by the store)
            else:
                row = db.hot.row(s, self.session_id)
            if row is None:
                raise SessionGone(self.session_id)
            status, turns, settled, last_act, policy_id, version, document_hash = row[:7]
            if status == "ended":
                raise SessionEnded(self.session_id)
            if row[9] is not None:
                return False  # older inputs wait: this one is stored and queued behind them
            if not self._load(s, turns, policy_id, version, document_hash,
                              cached_only=inline is not None):
                return False
            if last_act > settled:
                self._cancelled = db.hot.pending_seqs(s, self.session_id, settled)
            if db.postgres:
                assert isinstance(s, Connection)
                self._counters = (row[7], row[8], last_act, settled, status)
                self._reserved = row[10]
                self._s, kept = s, True
        finally:
            if not kept:
                self._close(s)
        self._input = Arrived(0, arrival.text, arrival.intent)
        # ``input_id`` is added when the entries are numbered, once the input has its id.
        self._entries.append({"type": "input", "text": arrival.text, "intent": arrival.intent})
        return True

    def _store_arrival(self) -> None:
        """Store the arrival as a pending input (it becomes an ordinary one), in a
        transaction of its own, under its reserved id when it has one (a fresh turn on
        PostgreSQL keeps its row lock meanwhile)."""
        arrival = self.arrival
        assert arrival is not None
        self.target = insert_input(self.db, self.session_id, arrival.text, arrival.intent,
                                   self._reserved)
        self.arrival, self._reserved = None, None
        self.stored = True
        if self._input is not None:
            self._input = Arrived(self.target, self._input.text, self._input.intent)
            self._entries[0]["input_id"] = self.target

    @property
    def input_id(self) -> int:
        """The id of the input this turn runs, as far as it is known (0: not yet)."""
        return self.target or self._reserved or 0

    def step(self, stop: Callable[[], bool]) -> TurnResult | None:
        """Begin (first call), run one slice, and commit when the turn finished.

        One call is one hop to a worker thread; ``None`` means the turn is still
        running (stopped by ``stop`` or at the end of its slice).
        """
        if self._input is None:
            if self.arrival is not None and not self._begin_fresh():
                self._store_arrival()
            if self.arrival is None and self.begin():
                return self.result
        if not self._ran and self.run_slice(stop) == "running":
            if self.arrival is not None and not stop():
                self._store_arrival()  # a long turn: make the input durable before going on
            return None
        return self.commit("done")

    def try_inline(self, budget_ms: float) -> TurnResult | None:
        """An idle SQLite session's whole turn, waiting for nothing long: begin, one slice
        of at most ``budget_ms``, and the commit if the write lock comes free within
        ``server.db.inline.INLINE_LOCK_WAIT_MS`` (writers hold it for well under a millisecond).

        Meant for the event loop, where a short turn costs far less than a hop to a
        worker thread (and its GIL hand-offs). ``None``: not finished; ``step`` goes on
        from where this stopped, nothing repeated and nothing lost.
        """
        assert self.arrival is not None and not self.db.postgres
        inline = self.db.inline()
        if inline is None or not self._begin_fresh(inline):
            return None
        slice_ms, self.slice_ms = self.slice_ms, budget_ms
        try:
            if self.run_slice(lambda: False) == "running":
                return None
        finally:
            self.slice_ms = slice_ms
        self._ran = True
        writer = inline.writer()
        return None if writer is None else self.commit("done", writer)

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
                attach_reading(self._entries, turn)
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
    def commit(self, outcome: str,
               begun: Connection | InlineConnection | None = None) -> TurnResult:
        """Write the turn; in ``begun``'s transaction when given."""
        assert self._input is not None and self.cache is not None
        hot = self.db.hot
        state: str | None = None
        oversized = False
        if not self._rejected:
            state, too_large = state_text(self.cache.session, self.max_state_bytes)
            if too_large is not None:  # the turn is not kept: its input is answered so
                oversized = self._rejected = True
                self._entries = [e for e in self._entries if e["type"] in ("recovered", "input")]
                self._entries.append(too_large)
        outcome = "not_kept" if oversized else "rejected" if self._rejected else outcome
        closing: Entry = {"type": "turn", "input_id": self._input.id,
                          "status": self._turn_status, "outcome": outcome}
        entries = [*self._entries, closing]
        s = begun or self._s or self.db.write_conn()
        try:
            if isinstance(s, Connection) and not s.in_transaction():
                s.begin()
            row = self._counters or hot.counters(s, self.session_id)
            if row is None:
                raise SessionGone(self.session_id)
            last_event, ack_mode, last_act, settled, status = row
            input_id = self._input.id
            now = hot.now()
            arrival = self.arrival

            def store_arrival(input_id: int | None = None) -> int:
                assert arrival is not None and self._input is not None
                return hot.insert_input(
                    s, self.session_id, self._input.text, self._input.intent,
                    hot.stamp(arrival.received), outcome, last_event + 1,
                    last_event + len(entries), now, input_id)

            if arrival is not None:  # stored now, with its turn
                input_id = self._reserved if self._reserved is not None else store_arrival()
                closing["input_id"] = input_id
            rows = number_entries(self.session_id, entries, last_event, input_id)
            cancelled = [q for e in entries if e["type"] == "cancelled" for q in e["seqs"]]
            acts = [int(e["seq"]) for e in entries if e["type"] == "act"]
            turns = self.cache.turns
            if not self._rejected:
                status = str(self.cache.session.status)
                turns += 1
            elif oversized:
                closing["status"] = status
            last_act = max(last_act, *acts) if acts else last_act
            settled = max(settled, *cancelled) if cancelled else settled
            if not ack_mode and status != "running":
                settled = max(settled, last_act)
            with hot.pipeline(s):  # (PostgreSQL: the writes and the commit, one round trip)
                if arrival is not None and self._reserved is not None:
                    store_arrival(self._reserved)
                hot.insert_events(s, rows, now)
                hot.update_session(s, self.session_id, last_event=rows[-1]["id"],
                                   last_act=last_act, settled=settled, status=status,
                                   turns=turns, state=state, now=now)
                if self.arrival is None:
                    hot.mark_done(s, input_id, outcome, entries[0]["id"], entries[-1]["id"],
                                  now)
                if self.db.postgres:
                    # Streams in other processes read the turn at commit.
                    hot.notify(s, LOG_CHANNEL, log_notice(self.session_id, rows[-1]["id"]))
                s.commit()
            self.cache.turns = turns
            if oversized:
                self.cache = None  # memory is ahead of the kept state: reload it next turn
        except BaseException:
            self.cache = None  # memory may be ahead of the database now
            s.rollback()
            raise
        finally:
            s.close()
            self._s = None
        if self.arrival is not None:
            self.target, self.arrival, self.stored = input_id, None, True
        self._input = Arrived(input_id, self._input.text, self._input.intent)
        self.result = TurnResult(input_id, status, outcome, entries)
        return self.result

    def abort(self) -> None:
        """Give up the turn without writing (memory is discarded)."""
        self.cache = None
        if self._s is not None:
            self._close(self._s)
            self._s = None

    @staticmethod
    def _close(s: Connection | InlineConnection) -> None:
        s.rollback()
        s.close()
