"""Synthesis job rows: creation, the public JSON, state changes (synchronous)."""

from __future__ import annotations

from typing import Any

from sqlalchemy import or_, select, update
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
        "attempts": j.attempts or 0,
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
               when: str | tuple[str, ...], owned_by: int | None = None, **values: Any) -> bool:
    """Move a job from ``when`` (a status or several) to ``status``; False when it was
    in none of them (or, with ``owned_by``, belongs to another server now)."""
    states = (when,) if isinstance(when, str) else when
    q = update(JOBS).where(JOBS.c.id == job_id, JOBS.c.status.in_(states))
    if owned_by is not None:
        q = q.where(JOBS.c.owner == owned_by)
    done = s.execute(q.values(status=status, message=message, updated_at=utcnow(), **values))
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


def reclaim(db: Database, me: int, max_attempts: int, reason: str, *,
            owners: list[int | None] | None = None, job_id: int | None = None) -> list[int]:
    """Take over the active jobs of ``owners`` (every owner when None; ``None`` in the list
    stands for the unowned jobs; only ``job_id`` when given) for the server ``me``; the ids
    of those it should now run, oldest first.

    A queued job stays queued. A running one lost its worker (``reason``): it is queued
    again, from the start and with the same seed, unless it has had ``max_attempts`` runs
    already, when it fails saying so; one whose cancel was asked is cancelled. On PostgreSQL
    the rows are locked ``FOR UPDATE SKIP LOCKED``: when several live servers see the same
    lost owner, each job goes to exactly one of them."""
    with db.write() as s, s.begin():
        q = select(JOBS.c.id, JOBS.c.status, JOBS.c.attempts, JOBS.c.cancel_requested).where(
            JOBS.c.status.in_(ACTIVE))
        if owners is not None:
            owned = JOBS.c.owner.in_([o for o in owners if o is not None])
            q = q.where(or_(owned, JOBS.c.owner.is_(None)) if None in owners else owned)
        if job_id is not None:
            q = q.where(JOBS.c.id == job_id)
        if db.postgres:
            q = q.with_for_update(skip_locked=True)
        ids: list[int] = []
        for jid, status, attempts, cancel in s.execute(q.order_by(JOBS.c.id)).all():
            runs = int(attempts or 0)
            where = update(JOBS).where(JOBS.c.id == jid)
            if cancel:
                s.execute(where.values(status="cancelled", owner=me, updated_at=utcnow(),
                                       message=f"cancelled ({reason})"))
            elif status == "running" and runs >= max_attempts:
                s.execute(where.values(
                    status="failed", owner=me, updated_at=utcnow(),
                    message=f"failed after {runs} attempts: each time {reason} before the job "
                    "finished; start it again to try once more"))
            else:
                values: dict[str, Any] = {"owner": me, "status": "queued",
                                          "updated_at": utcnow()}
                if status == "running":
                    values.update(progress=0.0, best_costs=[], message=(
                        f"queued again: {reason} (attempt {runs + 1} of {max_attempts} "
                        "starts when a worker is free)"))
                s.execute(where.values(**values))
                ids.append(int(jid))
        return ids


def requeue_own(db: Database, me: int, message: str) -> int:
    """A graceful stop: this server's running jobs go back to the queue (their run is not
    counted: it did not fail), and all its active jobs lose their owner, for the next server
    to take. Unowned, none can be claimed by a worker of this server that is still
    finishing, or that the pool had already handed a queued job."""
    with db.write() as s, s.begin():
        mine = (JOBS.c.owner == me, JOBS.c.status.in_(ACTIVE))
        done = s.execute(update(JOBS).where(*mine, JOBS.c.status == "running")
                         .values(status="queued", progress=0.0, best_costs=[],
                                 attempts=JOBS.c.attempts - 1, message=message,
                                 updated_at=utcnow()))
        s.execute(update(JOBS).where(*mine).values(owner=None))
        return int(getattr(done, "rowcount", 0) or 0)


def active_owners(db: Database) -> list[int | None]:
    """The owners of the active jobs; ``None`` when some have none (a server stopped)."""
    with db.read() as s:
        rows = s.scalars(select(SynthesisJob.owner).where(SynthesisJob.status.in_(ACTIVE))
                         .distinct())
        return [None if o is None else int(o) for o in rows]
