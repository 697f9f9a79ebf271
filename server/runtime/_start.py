"""Creating a session: run its start turn and store row and log in one transaction."""

from __future__ import annotations

import secrets
from dataclasses import dataclass
from typing import Any

import dmpl_core
from dmpl_core.errors import DmplError
from server._core import ProgramCache, content_hash
from server.db import documents
from server.db import policies as repo
from server.db.engine import Database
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
                    version: int | None) -> tuple[int, str, Any]:
    """``(version number, content hash, compiled program)``; the document is read only
    when its program is not cached."""
    with db.read_conn() as s:
        head = db.hot.policy_head(s, policy_id, version)
        if head is not None:
            number, digest = head
            program = programs.peek(digest)
            if program is None:
                program = programs.get(digest, db.hot.document(s, policy_id, number))
            return number, digest, program
    with db.read() as orm:  # say what is missing
        policy = repo.find(orm, policy_id)
        if policy is None:
            raise PolicyMissing(f"no policy with id {policy_id!r}")
        raise PolicyMissing(f"policy {policy.id} has no version {version}")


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
    pid: int | None
    number: int | None
    draft_hash: str | None = None
    if policy_id is None:
        pid = number = None
        draft_hash = content_hash(draft)
        program = programs.get(draft_hash, draft)
    else:
        pid = policy_id
        number, _digest, program = _policy_version(db, programs, policy_id, version)
    seed = seed if seed is not None else secrets.randbelow(2**31)
    session = dmpl_core.Session(program, seed=seed)
    head: Entry = {"type": "start", "policy_id": pid, "version": number, "seed": seed}
    if draft_hash is not None:
        head.update(draft=True, document_hash=draft_hash)
    entries: list[Entry] = [head]
    try:
        turn = session.start()
        while turn.status == "running":  # nothing can barge in before the id is known
            entries.extend(turn_entries(turn))
            turn = session.resume()
        entries.extend(turn_entries(turn))
    except DmplError as exc:
        entries.append(core_error(exc))
    status = str(session.status)
    entries.append({"type": "turn", "input_id": None, "status": status, "outcome": "done"})
    acts = [int(e["seq"]) for e in entries if e["type"] == "act"]
    last_act = max(acts, default=0)
    row: dict[str, Any] = {
        "id": secrets.token_urlsafe(18), "policy_id": pid, "version": number,
        "document_hash": draft_hash, "seed": seed, "state": session.to_state(),
        "status": status, "sender": sender, "ack_mode": ack_mode,
        "settled_seq": 0 if ack_mode else last_act, "last_act_seq": last_act,
        "last_event": len(entries),
    }
    with db.write_conn() as s, s.begin():
        if draft_hash is not None:
            documents.store(s, draft_hash, draft)
        db.hot.insert_session(s, row)
        db.hot.insert_events(s, number_entries(row["id"], entries, 0, None))
    out = {"id": row["id"], "status": status, "policy_id": pid, "version": number,
           "seed": seed, "draft": draft_hash is not None, "document_hash": draft_hash}
    return Started(out, entries, Loaded(session, 1))
