"""Creating a session: run its start turn and store row and log in one transaction."""

from __future__ import annotations

import secrets
import time
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import Connection

import dmpl_core
from dmpl_core.errors import DmplError
from server._core import ProgramCache, content_hash
from server.db import documents
from server.db import policies as repo
from server.db.engine import Database
from server.db.inline import InlineConnection
from server.runtime._state_cap import DEFAULT_MAX_STATE_BYTES, StateTooLarge, state_text
from server.runtime._store import Entry, number_entries
from server.runtime._turn import RESPONSE_TYPES, Loaded, core_error, turn_entries


class PolicyMissing(Exception):
    def __init__(self, what: str) -> None:
        super().__init__(what)
        self.what = what


@dataclass
class Started:
    row: dict[str, Any]
    entries: list[Entry]
    loaded: Loaded

    @property
    def events(self) -> list[Entry]:
        return [e for e in self.entries if e["type"] in RESPONSE_TYPES]


def _policy_version(db: Database, programs: ProgramCache, policy_id: int,
                    version: int | None, inline: InlineConnection | None = None,
                    ) -> tuple[int, str, Any]:
    """``(version number, content hash, compiled program)``; the document is read only
    when its program is not cached. On ``inline`` (the event loop's connection) it is
    not: the program is then ``None``."""
    s: Connection | InlineConnection = inline or db.read_conn()
    try:
        head = db.hot.policy_head(s, policy_id, version)
        if head is not None:
            number, digest = head
            program = programs.peek(digest)
            if program is None and inline is None:
                program = programs.get(digest, db.hot.document(s, policy_id, number))
            return number, digest, program
    finally:
        s.close()  # (the inline connection stays open)
    with db.read() as orm:  # say what is missing
        policy = repo.find(orm, policy_id)
        if policy is None:
            raise PolicyMissing(f"no policy with id {policy_id!r}")
        raise PolicyMissing(f"policy {policy.id} has no version {version}")


@dataclass
class StartWork:
    """A session's start in three stages: its program, its start turn, its rows.

    ``start_session`` runs them in one go. The runtime may run the first two on the
    event loop when they are short (a compiled program, a quick start turn) and store
    there when SQLite's write lock is free; whatever is left runs in the pool.
    """

    db: Database
    programs: ProgramCache
    policy_id: int | None
    version: int | None
    seed: int | None
    ack_mode: bool = False
    sender: str | None = None
    draft: Any = None
    max_state_bytes: int = DEFAULT_MAX_STATE_BYTES

    _program: Any = None
    _number: int | None = None
    _draft_hash: str | None = None
    _session: Any = None
    _turn: Any = None
    _entries: list[Entry] = field(default_factory=list)

    def prepare(self, inline: InlineConnection | None = None) -> bool:
        """Find the program (``False``: it would have to be compiled, and this runs
        ``inline``, on the event loop's connection)."""
        if self._program is not None:
            return True
        if self.policy_id is None:
            self._draft_hash = content_hash(self.draft)
            self._program = self.programs.get(self._draft_hash, self.draft)
        else:
            self._number, _digest, self._program = _policy_version(
                self.db, self.programs, self.policy_id, self.version, inline)
        return self._program is not None

    def run(self, budget_ms: float | None = None) -> bool:
        """Run the start turn, for at most ``budget_ms`` when given; ``True`` when done."""
        assert self._program is not None
        if self._session is None:
            self.seed = self.seed if self.seed is not None else secrets.randbelow(2**31)
            self._session = dmpl_core.Session(self._program, seed=self.seed)
            head: Entry = {"type": "start", "policy_id": self.policy_id,
                           "version": self._number, "seed": self.seed}
            if self._draft_hash is not None:
                head.update(draft=True, document_hash=self._draft_hash)
            self._entries = [head]
        stop = None
        if budget_ms is not None:
            deadline = time.monotonic() + budget_ms / 1000

            def stop() -> bool:
                return time.monotonic() > deadline
        try:
            turn = self._turn
            turn = self._session.start(stop) if turn is None else self._session.resume(stop)
            # Nothing can barge in before the id is known: only the budget ends a slice.
            while turn.status == "running":
                self._entries.extend(turn_entries(turn))
                self._turn = turn
                if budget_ms is not None:
                    return False
                turn = self._session.resume()
            self._entries.extend(turn_entries(turn))
        except DmplError as exc:
            self._entries.append(core_error(exc))
        self._turn = None
        status = str(self._session.status)
        self._entries.append({"type": "turn", "input_id": None, "status": status,
                              "outcome": "done"})
        return True

    def store(self, begun: Connection | InlineConnection | None = None) -> Started:
        """Write the session's row and log (in ``begun``'s transaction when given)."""
        session, entries, draft_hash = self._session, self._entries, self._draft_hash
        status = str(session.status)
        acts = [int(e["seq"]) for e in entries if e["type"] == "act"]
        last_act = max(acts, default=0)
        state, too_large = state_text(session, self.max_state_bytes)
        if too_large is not None:
            raise StateTooLarge(too_large)
        row: dict[str, Any] = {
            "id": secrets.token_urlsafe(18), "policy_id": self.policy_id,
            "version": self._number, "document_hash": draft_hash, "seed": self.seed,
            "state": state, "status": status, "sender": self.sender,
            "ack_mode": self.ack_mode, "settled_seq": 0 if self.ack_mode else last_act,
            "last_act_seq": last_act, "last_event": len(entries),
        }
        s = begun or self.db.write_conn()
        try:
            if isinstance(s, Connection) and not s.in_transaction():
                s.begin()
            if draft_hash is not None:
                assert isinstance(s, Connection)  # (drafts never start inline)
                documents.store(s, draft_hash, self.draft)
            with self.db.hot.pipeline(s):  # (PostgreSQL: the writes and the commit, one trip)
                self.db.hot.insert_session(s, row)
                self.db.hot.insert_events(s, number_entries(row["id"], entries, 0, None))
                s.commit()
        except BaseException:
            s.rollback()
            raise
        finally:
            s.close()
        out = {"id": row["id"], "status": status, "policy_id": self.policy_id,
               "version": self._number, "seed": self.seed, "draft": draft_hash is not None,
               "document_hash": draft_hash}
        return Started(out, entries, Loaded(session, 1))

    def finish(self) -> Started:
        """Whatever stages are left, waiting as long as needed."""
        self.prepare()
        if self._session is None or self._turn is not None:
            self.run()
        return self.store()


def start_session(
    db: Database,
    programs: ProgramCache,
    policy_id: int | None,
    version: int | None,
    seed: int | None,
    *,
    ack_mode: bool = False,
    sender: str | None = None,
    draft: Any = None,
) -> Started:
    """Start a session on a stored policy version, or on ``draft`` (a validated document,
    stored by content hash) when ``policy_id`` is ``None``."""
    return StartWork(db, programs, policy_id, version, seed, ack_mode, sender, draft).finish()
