"""Runs synthesis jobs in a pool of worker processes (spawned, never the event loop).

Ownership: each server process draws an ``owner`` number, writes it on the jobs it
accepts and, on PostgreSQL, holds the advisory lock ``(OWNER_LOCK, owner)`` for its
lifetime. Jobs whose owner is gone are taken over (``_store.reclaim``): at start on
SQLite (one process) every active job, and on PostgreSQL, at start and every
``RECLAIM_EVERY`` seconds, those whose owner's lock is free, each claimed by exactly one
live server (``FOR UPDATE SKIP LOCKED``). A queued job then runs; a running one lost its
worker and runs again from the start with the same seed, up to ``max_attempts`` runs in
all, then fails saying why. A worker process that dies under a live server is handled the
same way at once. A graceful stop puts the process's running jobs back in the queue and leaves
its active jobs unowned, so that none of its workers can claim one any more.
"""

from __future__ import annotations

import asyncio
import logging
import multiprocessing
import os
import secrets
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from sqlalchemy import Connection, text

from server.db.engine import Database
from server.jobs import _store

log = logging.getLogger("server.jobs")
OWNER_LOCK = 4243  # first key of the two-key advisory locks that mark live owners
LOST = "the server stopped"
DIED = "the worker process died"
STOPPING = "queued again: the server was stopped; the job runs when a server starts"
RECLAIM_EVERY = 5.0  # seconds between looks for the jobs of lost servers (PostgreSQL)


class JobRunner:
    def __init__(self, db: Database, workers: int, max_attempts: int = 3) -> None:
        self.db = db
        self.workers = max(1, workers)
        self.max_attempts = max(1, max_attempts)
        self.owner = secrets.randbelow(2**31 - 2) + 1
        self.tasks: set[asyncio.Task[Any]] = set()
        self._pool: ProcessPoolExecutor | None = None
        self._owner_conn: Connection | None = None
        self._reclaimed: list[int] = []

    # -- lifetime (blocking; called in a thread) --------------------------------------
    def open(self) -> int:
        """Take this process's owner lock and the jobs of gone owners (``resume`` runs
        them); how many were taken."""
        if self.db.postgres:
            conn = self.db.engine.connect()
            conn.execute(text("SELECT pg_advisory_lock(:a, :b)"),
                         {"a": OWNER_LOCK, "b": self.owner})
            conn.commit()
            self._owner_conn = conn
        self._reclaimed = self.reclaim_lost()
        return len(self._reclaimed)

    def reclaim_lost(self) -> list[int]:
        """Take over the jobs of servers that are gone; the ids to run."""
        if not self.db.postgres:
            return _store.reclaim(self.db, self.owner, self.max_attempts, LOST)
        gone = [o for o in _store.active_owners(self.db)
                if o is None or (o != self.owner and self._gone(o))]
        if not gone:
            return []
        return _store.reclaim(self.db, self.owner, self.max_attempts, LOST, owners=gone)

    def resume(self) -> None:
        """On the event loop, after ``open``: run the jobs taken over, and on PostgreSQL
        keep looking for those of servers lost later."""
        for job_id in self._reclaimed:
            self.submit(job_id)
        self._reclaimed = []
        if self.db.postgres:
            self._spawn(self._watch_owners())

    async def _watch_owners(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            await asyncio.sleep(RECLAIM_EVERY)
            try:
                ids = await loop.run_in_executor(None, self.reclaim_lost)
            except Exception:  # the database is away for a moment: look again later
                log.warning("could not look for the jobs of lost servers", exc_info=True)
                continue
            for job_id in ids:
                log.info("synthesis job %s: taken over from a lost server", job_id)
                self.submit(job_id)

    def _gone(self, owner: int) -> bool:
        with self.db.engine.connect() as conn:
            free = bool(conn.execute(text("SELECT pg_try_advisory_lock(:a, :b)"),
                                     {"a": OWNER_LOCK, "b": owner}).scalar())
            if free:
                conn.execute(text("SELECT pg_advisory_unlock(:a, :b)"),
                             {"a": OWNER_LOCK, "b": owner})
            conn.commit()
            return free

    async def shutdown(self) -> None:
        """Graceful stop: this process's active jobs become ``interrupted`` (their
        workers see it and stop), the pool is let go."""
        await asyncio.get_running_loop().run_in_executor(None, self.close)
        for task in list(self.tasks):
            task.cancel()
        await asyncio.gather(*self.tasks, return_exceptions=True)

    def close(self) -> None:
        _store.requeue_own(self.db, self.owner, STOPPING)
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
        if self._owner_conn is not None:
            self._owner_conn.close()  # the session ends: its advisory lock goes with it
            self._owner_conn = None

    # -- jobs ---------------------------------------------------------------------------
    def pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"))
        return self._pool

    def submit(self, job_id: int) -> None:
        self._spawn(self._run(job_id))

    def _spawn(self, coro: Any) -> None:
        task = asyncio.get_running_loop().create_task(coro)
        self.tasks.add(task)
        task.add_done_callback(self.tasks.discard)

    async def _run(self, job_id: int) -> None:
        # Imported at the first job: it brings in the synthesis package, which a server
        # that only chats never needs (the worker process imports it again anyway).
        from server.jobs._worker import run_job

        loop = asyncio.get_running_loop()
        pool = self.pool()
        try:
            status = await loop.run_in_executor(
                pool, run_job, self.db.engine.url.render_as_string(hide_password=False),
                job_id, os.getpid(), self.owner)
            log.info("synthesis job %s: %s", job_id, status)
        except asyncio.CancelledError:
            raise
        except BrokenProcessPool:
            log.error("synthesis job %s: the worker pool broke (a worker process died)", job_id)
            if self._pool is pool:
                self._pool = None  # a broken pool takes no more work; the next gets a new one
            # Its running job is retried (or fails, past max_attempts); the jobs that were
            # waiting in the same pool are still queued and simply go to the new one.
            again = await loop.run_in_executor(
                None, lambda: _store.reclaim(self.db, self.owner, self.max_attempts, DIED,
                                             job_id=job_id))
            for retry in again:
                self.submit(retry)
        except Exception as exc:  # the pool refused the job (e.g. it is shutting down)
            log.exception("synthesis job %s could not run", job_id)
            await loop.run_in_executor(None, self._fail, job_id, f"could not run: {exc}")

    def _fail(self, job_id: int, message: str) -> None:
        with self.db.write() as s, s.begin():
            _store.set_status(s, job_id, "failed", message, when=("queued", "running"))
