"""The event loop's own SQLite connection: it shares the process's writer lock, waits
briefly for it and for other processes' writers, and always gives the lock back."""

from __future__ import annotations

import sqlite3
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import text

from server.db._writer_lock import WriterLock
from server.db.engine import Database


@pytest.fixture
def db(tmp_path: Path) -> Iterator[Database]:
    database = Database(f"sqlite:///{tmp_path / 'x.db'}")
    with database.write_conn() as c:
        c.execute(text("CREATE TABLE t (a INTEGER)"))
        c.commit()
    yield database
    database.dispose()


def _rows(db: Database) -> list[int]:
    with db.read_conn() as c:
        return [r[0] for r in c.execute(text("SELECT a FROM t ORDER BY a"))]


def test_a_write_commits_and_gives_the_lock_to_the_engines_writers(db: Database) -> None:
    inline = db.inline()
    assert inline is not None and db.inline() is inline  # one per database
    writer = inline.writer()
    assert writer is not None
    writer.cursor().execute("INSERT INTO t VALUES (1)")
    writer.commit()
    with db.write_conn() as c:  # would block for ever if the lock were still held
        c.execute(text("INSERT INTO t VALUES (2)"))
        c.commit()
    assert _rows(db) == [1, 2]


def test_a_rolled_back_write_leaves_nothing_and_frees_the_lock(db: Database) -> None:
    inline = db.inline()
    assert inline is not None
    writer = inline.writer()
    assert writer is not None
    writer.cursor().execute("INSERT INTO t VALUES (1)")
    writer.rollback()
    assert _rows(db) == []
    again = inline.writer()
    assert again is not None
    again.rollback()


def test_it_does_not_wait_for_a_writer_of_this_process(db: Database) -> None:
    inline = db.inline()
    assert inline is not None
    holding, release = threading.Event(), threading.Event()

    def hold() -> None:
        with db.write_conn() as c:
            c.execute(text("INSERT INTO t VALUES (7)"))
            holding.set()
            release.wait(10)
            c.commit()

    t = threading.Thread(target=hold)
    t.start()
    try:
        assert holding.wait(10)
        assert inline.writer() is None  # busy: the caller hands its write to the pool
    finally:
        release.set()
        t.join()
    writer = inline.writer()
    assert writer is not None
    writer.commit()
    assert _rows(db) == [7]


def test_it_does_not_wait_for_another_processes_writer(db: Database, tmp_path: Path) -> None:
    inline = db.inline()
    assert inline is not None
    other = sqlite3.connect(tmp_path / "x.db", isolation_level=None)
    other.execute("BEGIN IMMEDIATE")
    try:
        assert inline.writer() is None
    finally:
        other.execute("ROLLBACK")
        other.close()
    writer = inline.writer()  # and the process lock was not left taken
    assert writer is not None
    writer.rollback()
    with db.write_conn() as c:
        c.execute(text("INSERT INTO t VALUES (3)"))
        c.commit()
    assert _rows(db) == [3]


def test_a_memory_database_has_none() -> None:
    memory = Database("sqlite://")
    try:
        assert memory.inline() is None
    finally:
        memory.dispose()


def test_inline_commits_leave_the_log_to_be_checkpointed(db: Database) -> None:
    inline = db.inline()
    assert inline is not None
    db.checkpoint()
    page = "x" * 4000  # about a page a commit: past SQLite's automatic 1000
    for k in range(1100):
        writer = inline.writer()
        assert writer is not None
        writer.cursor().execute("INSERT INTO t VALUES (?)", (k,))
        writer.cursor().execute("CREATE TABLE IF NOT EXISTS p (v TEXT)")
        writer.cursor().execute("INSERT INTO p VALUES (?)", (page,))
        writer.commit()
    assert inline.commits == 1100
    busy, frames, copied = db.checkpoint()
    assert busy == 0 and frames > 1100 and copied == frames
    assert len(_rows(db)) == 1100


def test_a_log_past_its_bound_is_started_over_while_turns_commit(
        db: Database, monkeypatch: pytest.MonkeyPatch) -> None:
    """A checkpoint that runs beside committing turns ends behind them, and SQLite starts
    the log over only when a write finds it all copied: past the bound the checkpoint
    holds the writers back, so the next commit starts the log over.

    (The log's size after that depends on how many turns committed meanwhile, which a
    loaded machine does not bound: whether it was started over is read from its header,
    whose salts SQLite draws anew each time.)"""
    monkeypatch.setattr("server.db.engine.WAL_LIMIT_BYTES", 64 * 1024)
    inline = db.inline()
    assert inline is not None
    stop = threading.Event()
    commits = [0]

    def turns() -> None:  # the event loop's commits, one after another
        while not stop.is_set():
            writer = inline.writer()
            if writer is None:
                continue
            writer.cursor().execute("CREATE TABLE IF NOT EXISTS p (v TEXT)")
            writer.cursor().execute("INSERT INTO p VALUES (?)", ("x" * 4000,))
            writer.commit()
            commits[0] += 1

    def after(n: int) -> None:
        goal = commits[0] + n
        while commits[0] < goal:
            threading.Event().wait(0.001)

    wal = Path(f"{db.engine.url.database}-wal")

    def salts() -> bytes:
        with wal.open("rb") as f:
            return f.read(24)[16:]

    thread = threading.Thread(target=turns)
    thread.start()
    try:
        after(300)
        first = salts()
        busy, frames, copied = db.checkpoint()
        after(1)
        restarted = salts() != first
    finally:
        stop.set()
        thread.join()
    assert frames > 300  # the log held the commits so far
    assert (busy, copied) == (0, frames)  # ... and all was copied, the writers held back
    assert restarted  # ... so a commit after it started the log over


def test_the_checkpoint_gets_the_writer_lock_before_writers_that_come_after_it() -> None:
    """``threading.Lock`` is not fair: a writer that comes later, or takes the lock again
    at once, can win it over a thread already waiting. The checkpoint's bounded pass waits
    behind the writer that holds the lock, and no other."""
    lock = WriterLock()
    order: list[str] = []
    assert lock.acquire()  # a turn is committing

    def checkpoint() -> None:
        assert lock.first(timeout=5.0)
        order.append("checkpoint")
        lock.release()

    def later_writer() -> None:
        assert lock.acquire(timeout=5.0)
        order.append("writer")
        lock.release()

    first = threading.Thread(target=checkpoint)
    first.start()
    while first.is_alive() and not lock._turnstile.locked():
        threading.Event().wait(0.001)
    later = threading.Thread(target=later_writer)
    later.start()
    threading.Event().wait(0.05)  # the later writer is waiting too
    lock.release()
    first.join()
    later.join()
    assert order == ["checkpoint", "writer"]


def test_a_writer_that_cannot_pass_the_turnstile_in_time_gives_up() -> None:
    lock = WriterLock()
    assert lock.acquire()
    waiting = threading.Thread(target=lambda: lock.first(timeout=5.0))
    waiting.start()
    while not lock._turnstile.locked():
        threading.Event().wait(0.001)
    assert not lock.acquire(timeout=0.02)  # the event loop's turn goes to the pool
    lock.release()
    waiting.join()
    lock.release()  # the checkpoint's
    assert lock.acquire(timeout=0.0)
