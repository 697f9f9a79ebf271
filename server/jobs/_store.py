"""Synthesis job rows: creation, the public JSON, state changes (synchronous)."""

from __future__ import annotations

from typing import Any

from sqlalchemy import select, update
from sqlalchemy.orm import Session

from server.db.engine import Database
from server.db.models import JOBS, SynthesisJob, iso, utcnow

ACTIVE = ("queued", "running")
FINAL = frozenset({"done", "failed", "cancelled", "interrupted"})


class JobGone(Exception):
    """No such job."""


def job_json(j: SynthesisJob) -> dict[str, Any]:
    """The job as the API shows it."""
    return {
        "id": j.id,
        "status": j.status,
        "progress": j.progress,
        "best_costs": list(j.best_costs or []),
        "message": j.message,
        "result": j.result,
        "transcript_set_id": j.transcript_set_id,
        "test_set_id": j.params.get("test_set_id"),
        "seed": j.params.get("seed"),
        "options": j.params.get("options", {}),
        "created_at": iso(j.created_at),
        "updated_at": iso(j.updated_at),
    }


def create(db: Database, set_id: int, params: dict[str, Any], owner: int) -> dict[str, Any]:
    with db.write() as s, s.begin():
        job = SynthesisJob(transcript_set_id=set_id, status="queued", params=params,
                           progress=0.0, best_costs=[], owner=owner,
                           message="waiting for a worker")
        s.add(job)
        s.flush()
        return job_json(job)


def get(db: Database, job_id: int) -> dict[str, Any]:
    with db.read() as s:
        job = s.get(SynthesisJob, job_id)
        if job is None:
            raise JobGone(job_id)
        return job_json(job)


def list_jobs(db: Database, limit: int) -> list[dict[str, Any]]:
    with db.read() as s:
        q = select(SynthesisJob).order_by(SynthesisJob.id.desc()).limit(limit)
        return [job_json(j) for j in s.scalars(q)]


def set_status(s: Session, job_id: int, status: str, message: str, *,
               when: str | tuple[str, ...], **values: Any) -> bool:
    """Move a job from ``when`` (a status or several) to ``status``; False when it was
    in none of them."""
    states = (when,) if isinstance(when, str) else when
    done = s.execute(
        update(JOBS).where(JOBS.c.id == job_id, JOBS.c.status.in_(states))
        .values(status=status, message=message, updated_at=utcnow(), **values)
    )
    return bool(getattr(done, "rowcount", 0))


def cancel(db: Database, job_id: int) -> dict[str, Any]:
    """A queued job is cancelled at once; a running one is asked to stop (its worker
    notices within a fraction of a second and marks it cancelled)."""
    with db.write() as s, s.begin():
        job = s.get(SynthesisJob, job_id)
        if job is None:
            raise JobGone(job_id)
        if job.status == "queued":
            set_status(s, job_id, "cancelled", "cancelled before it started", when="queued")
        elif job.status == "running":
            s.execute(update(JOBS).where(JOBS.c.id == job_id)
                      .values(cancel_requested=True, message="cancelling",
                              updated_at=utcnow()))
    return get(db, job_id)


def interrupt(db: Database, owners: list[int] | None, message: str) -> int:
    """Mark queued and running jobs of ``owners`` (every owner when None) interrupted."""
    with db.write() as s, s.begin():
        q = update(JOBS).where(JOBS.c.status.in_(ACTIVE))
        if owners is not None:
            q = q.where(JOBS.c.owner.in_(owners))
        done = s.execute(q.values(status="interrupted", message=message, updated_at=utcnow()))
        return int(getattr(done, "rowcount", 0) or 0)


def active_owners(db: Database) -> list[int]:
    with db.read() as s:
        rows = s.scalars(select(SynthesisJob.owner).where(SynthesisJob.status.in_(ACTIVE))
                         .distinct())
        return [int(o) for o in rows if o is not None]
