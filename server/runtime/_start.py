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
from server.db.models import SessionRow
from server.runtime._store import Entry, append_entries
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


def _policy_version(db: Database, policy_id: int, version: int | None) -> tuple[int, int, str, Any]:
    """``(policy id, version number, content hash, document)``."""
    with db.read() as s:
        policy = repo.find(s, policy_id)
        if policy is None:
            raise PolicyMissing(f"no policy with id {policy_id!r}")
        number = version if version is not None else policy.latest_version
        pv = repo.get_version(s, policy.id, number)
        if pv is None:
            raise PolicyMissing(f"policy {policy.id} has no version {number}")
        return policy.id, number, pv.content_hash, pv.document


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
        digest = draft_hash = content_hash(draft)
        document = draft
    else:
        pid, number, digest, document = _policy_version(db, policy_id, version)
    program = programs.get(digest, document)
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
    sid = secrets.token_urlsafe(18)
    with db.write() as s, s.begin():
        if draft_hash is not None:
            documents.store(s, draft_hash, draft)
        row = SessionRow(
            id=sid, policy_id=pid, version=number, document_hash=draft_hash, seed=seed,
            state=session.to_state(),
            status=status, sender=sender, ack_mode=ack_mode, acked_seq=0,
            settled_seq=0 if ack_mode else last_act, last_act_seq=last_act, turns=1,
            last_event=0,
        )
        s.add(row)
        s.flush()
        append_entries(s, row, entries, None)
        out = {"id": sid, "status": status, "policy_id": pid, "version": number, "seed": seed,
               "draft": draft_hash is not None, "document_hash": draft_hash}
    return Started(out, entries, Loaded(session, 1))
