"""Policies and their immutable versions (synchronous; run in worker threads)."""

from __future__ import annotations

from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from server._core import content_hash
from server.db.models import MAX_ID, Policy, PolicyVersion, SessionRow, iso, utcnow


def summary(p: Policy) -> dict[str, Any]:
    return {
        "id": p.id,
        "name": p.name,
        "version": p.latest_version,
        "public": p.public,
        "created_at": iso(p.created_at),
        "updated_at": iso(p.updated_at),
    }


def version_json(v: PolicyVersion, with_document: bool) -> dict[str, Any]:
    out: dict[str, Any] = {
        "number": v.number,
        "content_hash": v.content_hash,
        "author": v.author,
        "message": v.message,
        "created_at": iso(v.created_at),
    }
    if with_document:
        out["document"] = v.document
    return out


def by_name(s: Session, name: str) -> Policy | None:
    return s.scalars(select(Policy).where(Policy.name == name)).first()


def parse_ref(ref: str | int) -> int | str | None:
    """What a policy reference names: an id (all ASCII digits, or an int), a name (anything
    else), or ``None`` for a number no id can be: past the 32-bit column it would overflow
    SQLite's or PostgreSQL's integer. ``isascii`` keeps digits such as "²" for names."""
    if isinstance(ref, str):
        if not (ref.isascii() and ref.isdigit()):
            return ref
        if len(ref) > 10:
            return None
        ref = int(ref)
    return ref if 1 <= ref <= MAX_ID else None


def find(s: Session, ref: str | int) -> Policy | None:
    """A policy by id, or by name when ``ref`` is not a number."""
    named = parse_ref(ref)
    if named is None:
        return None
    return s.get(Policy, named) if isinstance(named, int) else by_name(s, named)


def create(
    s: Session, name: str, document: Any, *, public: bool, author: str, message: str | None
) -> Policy:
    policy = Policy(name=name, public=public, latest_version=1)
    s.add(policy)
    s.flush()
    s.add(
        PolicyVersion(
            policy_id=policy.id,
            number=1,
            document=document,
            content_hash=content_hash(document),
            author=author,
            message=message,
        )
    )
    return policy


def latest(s: Session, policy: Policy) -> PolicyVersion:
    return get_version(s, policy.id, policy.latest_version)  # type: ignore[return-value]


def get_version(s: Session, policy_id: int, number: int) -> PolicyVersion | None:
    return s.scalars(
        select(PolicyVersion).where(
            PolicyVersion.policy_id == policy_id, PolicyVersion.number == number
        )
    ).first()


def add_version(
    s: Session, policy: Policy, document: Any, *, author: str, message: str | None
) -> tuple[PolicyVersion, bool]:
    """A new version unless the document equals the latest one; ``(version, created)``."""
    digest = content_hash(document)
    current = latest(s, policy)
    if current.content_hash == digest:
        return current, False
    number = (
        s.scalar(select(func.max(PolicyVersion.number)).where(PolicyVersion.policy_id == policy.id))
        or 0
    ) + 1
    version = PolicyVersion(
        policy_id=policy.id,
        number=number,
        document=document,
        content_hash=digest,
        author=author,
        message=message,
    )
    s.add(version)
    policy.latest_version = number
    policy.updated_at = utcnow()
    return version, True


def versions(s: Session, policy_id: int) -> list[PolicyVersion]:
    return list(
        s.scalars(
            select(PolicyVersion)
            .where(PolicyVersion.policy_id == policy_id)
            .order_by(PolicyVersion.number)
        )
    )


def with_descriptions(s: Session) -> list[tuple[Policy, str | None]]:
    """Every policy (by id) with its latest document's ``description``, read in the query
    (JSON extraction on SQLite and PostgreSQL alike), so no document is loaded for a list."""
    description = PolicyVersion.document["description"].as_string()
    rows = s.execute(
        select(Policy, description)
        .join(PolicyVersion, (PolicyVersion.policy_id == Policy.id)
              & (PolicyVersion.number == Policy.latest_version))
        .order_by(Policy.id)
    )
    return [(p, d if isinstance(d, str) else None) for p, d in rows]


def session_ids(s: Session, policy_id: int) -> list[str]:
    return list(s.scalars(select(SessionRow.id).where(SessionRow.policy_id == policy_id)))
