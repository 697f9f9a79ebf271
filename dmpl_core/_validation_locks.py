"""Locked statements: the ``note`` convention that synthesis keeps (docs/synthesis.md).

A statement is locked when its ``note`` starts with ``[locked]``. Locks are kept only in
``main``: a component or an operator body is kept with the locked statement that uses it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from dmpl_core._validation_names import esc
from dmpl_core.errors import Issue

LOCK = "[locked]"
# a note that means a lock but is not written as one: "[Locked]", "locked:", "[lock] …"
_ALMOST = re.compile(r"^\s*\[?\s*lock(ed)?\b", re.IGNORECASE)


@dataclass(frozen=True)
class Lock:
    """A locked statement of ``main``: where it is, whether it is a fork branch, and the
    ``if`` guards of the statements that enclose it (outermost first)."""

    pointer: str
    statement: dict[str, Any]
    branch: bool
    guards: tuple[Any, ...]


def is_locked(stmt: Any) -> bool:
    note = stmt.get("note") if isinstance(stmt, dict) else None
    return isinstance(note, str) and note.startswith(LOCK)


def find_locks(doc: Any) -> tuple[list[Lock], list[Issue]]:
    """The outermost locked statements of ``main`` in document order, and every bad lock."""
    locks: list[Lock] = []
    issues: list[Issue] = []
    if not isinstance(doc, dict):
        return locks, issues
    if "dmpl" in doc:
        _walk(doc.get("main"), "/main", False, (), locks, issues, None)
        comps = doc.get("components")
        if isinstance(comps, dict):
            for name, stmt in comps.items():
                _walk(stmt, f"/components/{esc(str(name))}", False, (), None, issues,
                      "a component")
    else:
        _walk(doc, "", False, (), locks, issues, None)
    return locks, issues


def _walk(stmt: Any, ptr: str, branch: bool, guards: tuple[Any, ...],
          locks: list[Lock] | None, issues: list[Issue], unkeepable: str | None) -> None:
    if not isinstance(stmt, dict):
        return
    note = stmt.get("note")
    if isinstance(note, str) and not note.startswith(LOCK) and _ALMOST.match(note):
        issues.append(Issue(f"{ptr}/note", "This note looks like a lock, but synthesis only "
                            f"keeps statements whose note starts with exactly {LOCK!r}.",
                            f"write the note as \"{LOCK} {_ALMOST.sub('', note).strip(' :]-')}\"",
                            "bad_lock", "warning"))
    if is_locked(stmt):
        if unkeepable is not None:
            issues.append(Issue(f"{ptr}/note", f"A lock inside {unkeepable} is not kept: "
                                "synthesis keeps locked statements of main only.",
                                "lock the statement of main that runs it instead",
                                "bad_lock", "warning"))
        elif locks is not None:
            locks.append(Lock(ptr, stmt, branch, guards))
            locks = None  # a lock inside a locked statement changes nothing
    inner = guards + ((stmt["if"],) if "if" in stmt else ())
    for key, is_branch in (("@do", False), ("@fork", True)):
        body = stmt.get(key)
        if isinstance(body, list):
            for i, child in enumerate(body):
                _walk(child, f"{ptr}/{key}/{i}", is_branch, inner, locks, issues, unkeepable)
    if "@def" in stmt:
        # an operator body is kept only with a locked statement around it
        body_of = unkeepable or ("an operator body" if locks is not None else None)
        _walk(stmt.get("val"), f"{ptr}/val", False, (), None, issues, body_of)
