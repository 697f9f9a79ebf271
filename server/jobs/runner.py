"""Runs synthesis jobs in a pool of worker processes (spawned, never the event loop).

Ownership: each server process draws an ``owner`` number, writes it on the jobs it
accepts and, on PostgreSQL, holds the advisory lock ``(OWNER_LOCK, owner)`` for its
lifetime. At start, queued or running jobs whose owner's lock is free belong to a
process that is gone and are marked ``interrupted``; on SQLite (one process) all of
them are. A graceful stop marks the process's own active jobs ``interrupted``.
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
LOST = "the server stopped before the job finished; start it again"


class JobRunner:
    def __init__(self, db: Database, workers: int) -> None:
        self.db = db
        self.workers = max(1, workers)
        self.owner = secrets.randbelow(2**31 - 2) + 1
        self.tasks: set[asyncio.Task[Any]] = set()
        self._pool: ProcessPoolExecutor | None = None
        self._owner_conn: Connection | None = None

    # -- lifetime (blocking; called in a thread) --------------------------------------
    def open(self) -> int:
        """Take this process's owner lock; mark the jobs of gone owners interrupted."""
        if not self.db.postgres:
            return _store.interrupt(self.db, None, LOST)
        conn = self.db.engine.connect()
        conn.execute(text("SELECT pg_advisory_lock(:a, :b)"), {"a": OWNER_LOCK, "b": self.owner})
        conn.commit()
        self._owner_conn = conn
        gone = [o for o in _store.active_owners(self.db) if o != self.owner and self._gone(o)]
        return _store.interrupt(self.db, gone, LOST) if gone else 0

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
        _store.interrupt(self.db, [self.owner], LOST)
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
        task = asyncio.get_running_loop().create_task(self._run(job_id))
        self.tasks.add(task)
        task.add_done_callback(self.tasks.discard)

    async def _run(self, job_id: int) -> None:
        # Imported at the first job: it brings in the synthesis package, which a server
        # that only chats never needs (the worker process imports it again anyway).
        from server.jobs._worker import run_job

        loop = asyncio.get_running_loop()
        try:
            status = await loop.run_in_executor(
                self.pool(), run_job, self.db.engine.url.render_as_string(hide_password=False),
                job_id, os.getpid())
            log.info("synthesis job %s: %s", job_id, status)
        except asyncio.CancelledError:
            raise
        except BrokenProcessPool:
            log.error("synthesis job %s: the worker process died", job_id)
            self._pool = None  # a broken pool takes no more work; the next job gets a new one
            await loop.run_in_executor(None, self._fail, job_id, "the worker process died")
        except Exception as exc:  # the pool refused the job (e.g. it is shutting down)
            log.exception("synthesis job %s could not run", job_id)
            await loop.run_in_executor(None, self._fail, job_id, f"could not run: {exc}")

    def _fail(self, job_id: int, message: str) -> None:
        with self.db.write() as s, s.begin():
            _store.set_status(s, job_id, "failed", message, when=("queued", "running"))
