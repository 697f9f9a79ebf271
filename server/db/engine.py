"""Engine and session factory for SQLite (WAL) or PostgreSQL (psycopg 3)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from sqlalchemy import Connection, Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.exc import DisconnectionError
from sqlalchemy.orm import sessionmaker

from server.db._writer_lock import WriterLock
from server.db.hot import HotSql
from server.db.inline import SQLITE_PRAGMAS, WAL_LIMIT_BYTES, InlineConnection


def normalise_url(url: str) -> str:
    """Map ``postgres://``/``postgresql://`` to the psycopg 3 driver."""
    if url.startswith("postgres://"):
        url = "postgresql://" + url[len("postgres://") :]
    if url.startswith("postgresql://"):
        url = "postgresql+psycopg://" + url[len("postgresql://") :]
    return url


def is_postgres(engine: Engine) -> bool:
    return engine.dialect.name == "postgresql"


def make_engine(url: str, writer_lock: WriterLock | None = None) -> Engine:
    """An engine for ``url``; a SQLite file and its folder are created when missing.

    SQLite writers of this process take ``writer_lock`` (a new one when not given)."""
    url = normalise_url(url)
    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite":
        if parsed.database and parsed.database != ":memory:":
            Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(
            url, connect_args={"check_same_thread": False, "timeout": 30}, pool_size=20
        )
        event.listen(engine, "connect", _sqlite_pragmas)
        _serialise_sqlite_writers(engine, writer_lock or WriterLock())
        return engine
    engine = create_engine(url, pool_size=10, max_overflow=40)
    _ping_when_idle(engine)
    return engine


PING_IDLE_S = 1.0
"""A pooled PostgreSQL connection idle longer than this is pinged before it is handed out."""


def _ping_when_idle(engine: Engine) -> None:
    """SQLAlchemy's ``pool_pre_ping``, for connections that sat idle only.

    A ping is a round trip, and a PostgreSQL turn checks a connection out twice: pinging
    every checkout was two of its dozen round trips. A connection in steady use has just
    answered; one that sat idle may have been cut off (a server restart, a proxy), and a
    failed ping makes the pool replace it before anyone uses it, as ``pool_pre_ping`` does.
    """

    def checkout(dbapi_conn: Any, record: Any, _proxy: Any) -> None:
        if time.monotonic() - record.info.get("checked_in", 0.0) <= PING_IDLE_S:
            return
        try:
            alive = engine.dialect.do_ping(dbapi_conn)
        except Exception as exc:
            raise DisconnectionError(str(exc)) from exc
        if not alive:
            raise DisconnectionError("the connection did not answer its ping")

    def checkin(_dbapi_conn: Any, record: Any) -> None:
        record.info["checked_in"] = time.monotonic()

    event.listen(engine, "checkout", checkout)
    event.listen(engine, "checkin", checkin)


def _sqlite_pragmas(dbapi_conn: Any, _record: Any) -> None:
    # We emit BEGIN ourselves (below), so that writers can take the lock up front.
    dbapi_conn.isolation_level = None
    cur = dbapi_conn.cursor()
    for pragma in SQLITE_PRAGMAS:
        cur.execute(pragma)
    cur.execute(f"PRAGMA busy_timeout={BUSY_TIMEOUT_MS}")
    cur.close()


BUSY_TIMEOUT_MS = 30_000
"""How long a SQLite writer waits for another process's write transaction."""


def _serialise_sqlite_writers(engine: Engine, lock: WriterLock) -> None:
    """Writers begin IMMEDIATE, one at a time per process.

    A deferred transaction that reads and then writes can fail with SQLITE_BUSY when
    another writer committed in between, hence IMMEDIATE. And SQLite's busy handler
    waits by sleeping (up to 100 ms a try), which collapses throughput under many
    concurrent writers; a process-wide lock makes them queue instead.
    """

    # BEGIN goes straight to the driver: through ``exec_driver_sql`` it cost more than
    # the turn's own statements (a result object and the execution events, for nothing).
    def begin(conn: Any) -> None:
        driver = conn.connection.driver_connection
        if conn.get_execution_options().get("write", False):
            lock.acquire()
            conn.info["holds_write_lock"] = True
            try:
                driver.execute("BEGIN IMMEDIATE")
            except BaseException:
                release(conn)
                raise
        else:
            driver.execute("BEGIN")

    def release(conn: Any) -> None:
        if conn.info.pop("holds_write_lock", False):
            lock.release()

    event.listen(engine, "begin", begin)
    event.listen(engine, "commit", release)
    event.listen(engine, "rollback", release)


class Database:
    """The engine plus two session factories (readers and writers), the same two as
    Core connections, the turn path's fixed statements (``hot``), and on SQLite the
    event loop's own connection (``inline``)."""

    def __init__(self, url: str) -> None:
        self._writer_lock = WriterLock()
        self.engine = make_engine(url, self._writer_lock)
        self.postgres = is_postgres(self.engine)
        self.hot = HotSql(self.postgres)
        self._writer = self.engine.execution_options(write=True)
        self._inline: InlineConnection | None = None
        self.read = sessionmaker(self.engine, expire_on_commit=False)
        self.write = sessionmaker(self._writer, expire_on_commit=False)

    def read_conn(self) -> Connection:
        return self.engine.connect()

    def write_conn(self) -> Connection:
        return self._writer.connect()

    def inline(self) -> InlineConnection | None:
        """The event loop's connection (SQLite on a file only), made on first use."""
        if self._inline is None:
            database = self.engine.url.database
            if self.postgres or not database or database == ":memory:":
                return None
            self._inline = InlineConnection(database, self._writer_lock)
        return self._inline

    def checkpoint(self) -> tuple[int, int, int]:
        """Copy SQLite's write-ahead log into the database file without blocking its
        writers (``PASSIVE``); ``(busy, frames in the log, frames copied)``.

        Turns commit while it copies, so it ends behind them and the log goes on growing
        (SQLite starts it over only when a write finds it all copied). Past
        ``WAL_LIMIT_BYTES`` a second pass copies the rest with this process's writers held
        back (a few milliseconds; the event loop's turns that cannot wait go to the pool),
        and the next write starts the log over."""
        with self.engine.connect() as c:
            driver: Any = c.connection.driver_connection
            busy, frames, copied = driver.execute("PRAGMA wal_checkpoint(PASSIVE)").fetchone()
            page = int(driver.execute("PRAGMA page_size").fetchone()[0])
            if frames * page > WAL_LIMIT_BYTES and self._writer_lock.first(timeout=1.0):
                try:
                    busy, frames, copied = driver.execute(
                        "PRAGMA wal_checkpoint(PASSIVE)").fetchone()
                finally:
                    self._writer_lock.release()
        return int(busy), int(frames), int(copied)

    def dispose(self) -> None:
        if self._inline is not None:
            self._inline.dispose()
            self._inline = None
        self.engine.dispose()
