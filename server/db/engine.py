"""Engine and session factory for SQLite (WAL) or PostgreSQL (psycopg 3)."""

from __future__ import annotations

import sqlite3
import threading
from pathlib import Path
from typing import Any

from sqlalchemy import Connection, Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.exc import OperationalError
from sqlalchemy.orm import sessionmaker

from server.db.hot import HotSql


def normalise_url(url: str) -> str:
    """Map ``postgres://``/``postgresql://`` to the psycopg 3 driver."""
    if url.startswith("postgres://"):
        url = "postgresql://" + url[len("postgres://") :]
    if url.startswith("postgresql://"):
        url = "postgresql+psycopg://" + url[len("postgresql://") :]
    return url


def is_postgres(engine: Engine) -> bool:
    return engine.dialect.name == "postgresql"


def make_engine(url: str) -> Engine:
    """An engine for ``url``; a SQLite file and its folder are created when missing."""
    url = normalise_url(url)
    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite":
        if parsed.database and parsed.database != ":memory:":
            Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(
            url, connect_args={"check_same_thread": False, "timeout": 30}, pool_size=20
        )
        event.listen(engine, "connect", _sqlite_pragmas)
        _serialise_sqlite_writers(engine)
        return engine
    return create_engine(url, pool_size=10, max_overflow=40, pool_pre_ping=True)


def _sqlite_pragmas(dbapi_conn: Any, _record: Any) -> None:
    # We emit BEGIN ourselves (below), so that writers can take the lock up front.
    dbapi_conn.isolation_level = None
    cur = dbapi_conn.cursor()
    cur.execute("PRAGMA journal_mode=WAL")
    cur.execute("PRAGMA synchronous=NORMAL")
    cur.execute("PRAGMA foreign_keys=ON")
    cur.execute(f"PRAGMA busy_timeout={BUSY_TIMEOUT_MS}")
    cur.close()


BUSY_TIMEOUT_MS = 30_000
"""How long a SQLite writer waits for another process's write transaction."""


class WriterBusy(Exception):
    """Another writer held SQLite's write lock for longer than ``write_conn_within`` waits."""


def _serialise_sqlite_writers(engine: Engine) -> None:
    """Writers begin IMMEDIATE, one at a time per process.

    A deferred transaction that reads and then writes can fail with SQLITE_BUSY when
    another writer committed in between, hence IMMEDIATE. And SQLite's busy handler
    waits by sleeping (up to 100 ms a try), which collapses throughput under many
    concurrent writers; a process-wide lock makes them queue instead.
    """
    lock = threading.Lock()

    # BEGIN goes straight to the driver: through ``exec_driver_sql`` it cost more than
    # the turn's own statements (a result object and the execution events, for nothing).
    def begin(conn: Any) -> None:
        driver = conn.connection.driver_connection
        options = conn.get_execution_options()
        if options.get("write", False):
            wait_ms = options.get("wait_ms")  # None: as long as it takes
            if not lock.acquire(timeout=-1 if wait_ms is None else wait_ms / 1000):
                raise WriterBusy
            conn.info["holds_write_lock"] = True
            try:
                if wait_ms is not None:  # and as briefly for another process's writer
                    driver.execute(f"PRAGMA busy_timeout = {int(wait_ms)}")
                    try:
                        driver.execute("BEGIN IMMEDIATE")
                    except sqlite3.OperationalError as exc:
                        raise WriterBusy from exc
                    finally:
                        driver.execute(f"PRAGMA busy_timeout = {BUSY_TIMEOUT_MS}")
                else:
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
    Core connections, and the turn path's fixed statements (``hot``)."""

    def __init__(self, url: str) -> None:
        self.engine = make_engine(url)
        self.postgres = is_postgres(self.engine)
        self.hot = HotSql(self.postgres)
        self._writer = self.engine.execution_options(write=True)
        self._bounded_writers: dict[int, Engine] = {}
        self.read = sessionmaker(self.engine, expire_on_commit=False)
        self.write = sessionmaker(self._writer, expire_on_commit=False)

    def read_conn(self) -> Connection:
        return self.engine.connect()

    def write_conn(self) -> Connection:
        return self._writer.connect()

    def write_conn_within(self, wait_ms: int) -> Connection | None:
        """A SQLite writer whose transaction has begun, or ``None`` when the write lock
        (held by a writer of this process or another) was not free within ``wait_ms``."""
        assert not self.postgres
        writer = self._bounded_writers.get(wait_ms)
        if writer is None:  # (an option engine is costly to make: one per wait)
            writer = self._bounded_writers[wait_ms] = self._writer.execution_options(
                wait_ms=wait_ms)
        conn = writer.connect()
        try:
            conn.begin()
        except (WriterBusy, OperationalError) as exc:
            conn.close()
            if isinstance(exc, OperationalError) and not isinstance(exc.orig, WriterBusy):
                raise
            return None
        except BaseException:
            conn.close()
            raise
        return conn

    def dispose(self) -> None:
        self.engine.dispose()
