"""The event loop's own SQLite connection, for the turns and starts it runs inline.

A short turn on the loop reads its session and writes its rows in well under a
millisecond; checking a connection out of SQLAlchemy's pool twice and running its
transaction events cost about 65 µs of that (measured), 6% of a turn. This is one
``sqlite3`` handle that only the event loop's thread uses. It takes the same
process-wide writer lock as the engine's writers, and it waits briefly, never long:
a write that cannot begin within ``wait_ms`` is handed to the pool instead.

It never checkpoints the write-ahead log itself: SQLite's automatic checkpoint runs in
the committing connection, every 1000 pages, and stalled the loop for 7–17 ms each time
(measured). The runtime checkpoints in a worker thread instead (``Database.checkpoint``)
every ``CHECKPOINT_EVERY`` commits of this connection.
"""

from __future__ import annotations

import sqlite3
from typing import Any

from server.db._writer_lock import WriterLock

INLINE_LOCK_WAIT_MS = 5
"""How long an inline write waits for SQLite's write lock (this process's or another's)
before the turn hands its commit to the pool."""

CHECKPOINT_EVERY = 250
"""Inline commits between two background checkpoints (a turn writes a few pages)."""

WAL_LIMIT_BYTES = 64 * 1024 * 1024
"""The write-ahead log's bound. A checkpoint that runs while turns commit never catches up
with them, and SQLite starts the log over only once it has: under steady load the log grew
by about 33 KB a turn (228 MB in five seconds, measured). Past this size a checkpoint holds
the writers back until it is done (``Database.checkpoint``), and the file is cut back to it."""

SQLITE_PRAGMAS = (
    "PRAGMA journal_mode=WAL",
    "PRAGMA synchronous=NORMAL",
    "PRAGMA foreign_keys=ON",
    f"PRAGMA journal_size_limit={WAL_LIMIT_BYTES}",
)
"""Every connection's settings (the engine's and the event loop's)."""


class InlineConnection:
    """Reads run without a transaction (each statement on its own, as the engine's
    readers do on the hot path); a write is one ``BEGIN IMMEDIATE`` … ``commit``."""

    def __init__(self, path: str, writer_lock: WriterLock,
                 wait_ms: int = INLINE_LOCK_WAIT_MS) -> None:
        # Made on whichever thread first needs it, used by the loop's thread only.
        self._raw = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
        for pragma in SQLITE_PRAGMAS:
            self._raw.execute(pragma)
        # Another process's writer is waited for as briefly as this process's are.
        self._raw.execute(f"PRAGMA busy_timeout={int(wait_ms)}")
        self._raw.execute("PRAGMA wal_autocheckpoint=0")
        self._lock = writer_lock
        self._wait_s = wait_ms / 1000
        self._writing = False
        self.commits = 0
        """Commits since the runtime last asked for a checkpoint (it resets this)."""

    def cursor(self) -> Any:
        return self._raw.cursor()

    def writer(self) -> InlineConnection | None:
        """This connection with a write transaction begun, or ``None`` when the write
        lock (of this process or another) was not free within the wait."""
        assert not self._writing, "one inline write at a time"
        if not self._lock.acquire(timeout=self._wait_s):
            return None
        try:
            self._raw.execute("BEGIN IMMEDIATE")
        except sqlite3.OperationalError:  # SQLITE_BUSY: another process is writing
            self._lock.release()
            return None
        except BaseException:
            self._lock.release()
            raise
        self._writing = True
        return self

    def commit(self) -> None:
        self._end("COMMIT")
        self.commits += 1

    def rollback(self) -> None:
        self._end("ROLLBACK")

    def close(self) -> None:
        """Nothing to give back: the connection stays open for the next inline turn."""

    def _end(self, how: str) -> None:
        try:
            if self._raw.in_transaction:
                self._raw.execute(how)
        finally:
            if self._writing:
                self._writing = False
                self._lock.release()

    def dispose(self) -> None:
        self._raw.close()
