"""A policy's saved test conversations (synchronous; run in worker threads)."""

from __future__ import annotations

from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from server import stored_json
from server.db.models import PolicyTest, iso, utcnow


def unreadable(t: PolicyTest) -> str | None:
    """Why the row's conversation cannot be served (``None``: it can): not the stored shape,
    or a value deeper than any write would accept now (rows from before that check)."""
    c = t.conversation
    if not isinstance(c, dict) or not isinstance(c.get("start"), list) \
            or not isinstance(c.get("steps"), list):
        return "the stored conversation is not {start: [...], steps: [...]}"
    if not all(isinstance(x, dict) and isinstance(x.get("input"), dict)
               and isinstance(x.get("acts"), list) for x in c["steps"]):
        return "a stored step is not {input: {...}, acts: [...]}"
    found = stored_json.problem(c)
    if found is not None:
        where, reason = found
        return f"the stored conversation at {where or '/'}: {reason}; save the test again"
    return None


def public(t: PolicyTest) -> dict[str, Any]:
    """The API's form: the conversation's ``start`` and ``steps`` beside the row's fields;
    a row that cannot be read has empty ones and says why in ``problem``."""
    why = unreadable(t)
    out: dict[str, Any] = {
        "id": t.id,
        "policy_id": t.policy_id,
        "name": t.name,
        "seed": t.seed,
        "start": t.conversation["start"] if why is None else [],
        "steps": t.conversation["steps"] if why is None else [],
        "created_at": iso(t.created_at),
        "updated_at": iso(t.updated_at),
    }
    if why is not None:
        out["problem"] = why
    return out


def of_policy(s: Session, policy_id: int) -> list[PolicyTest]:
    """The policy's tests in the order they were first saved."""
    return list(
        s.scalars(select(PolicyTest).where(PolicyTest.policy_id == policy_id)
                  .order_by(PolicyTest.id))
    )


def get(s: Session, policy_id: int, test_id: int) -> PolicyTest | None:
    """The test ``test_id`` if it belongs to ``policy_id``."""
    test = s.get(PolicyTest, test_id)
    return test if test is not None and test.policy_id == policy_id else None


def by_name(s: Session, policy_id: int, name: str) -> PolicyTest | None:
    return s.scalars(
        select(PolicyTest).where(PolicyTest.policy_id == policy_id, PolicyTest.name == name)
    ).first()


def create(s: Session, policy_id: int, name: str, seed: int,
           conversation: dict[str, Any]) -> PolicyTest:
    now = utcnow()
    test = PolicyTest(policy_id=policy_id, name=name, seed=seed, conversation=conversation,
                      created_at=now, updated_at=now)
    s.add(test)
    s.flush()
    return test


def replace(s: Session, test: PolicyTest, name: str, seed: int,
            conversation: dict[str, Any]) -> None:
    test.name = name
    test.seed = seed
    test.conversation = conversation
    test.updated_at = utcnow()
    s.flush()
