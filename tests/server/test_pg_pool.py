"""PostgreSQL's pool pings a connection that sat idle, and replaces it when the server
dropped it, before anyone uses it (``server.db.engine.PING_IDLE_S``)."""

from __future__ import annotations

import psycopg
import pytest
from sqlalchemy import text
from sqlalchemy.exc import OperationalError

from server.db.engine import Database


@pytest.mark.parametrize("db_url", ["postgresql"], indirect=True)
def test_an_idle_connection_cut_off_by_the_server_is_replaced_unseen(
        db_url: str, monkeypatch: pytest.MonkeyPatch) -> None:
    db = Database(db_url)
    try:
        with db.read_conn() as c:
            first = c.execute(text("SELECT pg_backend_pid()")).scalar_one()
        with psycopg.connect(db_url, autocommit=True) as admin:  # the server drops it
            admin.execute("SELECT pg_terminate_backend(%s)", [first])
        monkeypatch.setattr("server.db.engine.PING_IDLE_S", 0.0)  # it has sat idle
        with db.read_conn() as c:
            again = c.execute(text("SELECT pg_backend_pid()")).scalar_one()
        assert again != first
    finally:
        db.dispose()


@pytest.mark.parametrize("db_url", ["postgresql"], indirect=True)
def test_a_connection_in_steady_use_is_not_pinged(db_url: str) -> None:
    db = Database(db_url)
    try:
        with db.read_conn() as c:
            first = c.execute(text("SELECT pg_backend_pid()")).scalar_one()
        with psycopg.connect(db_url, autocommit=True) as admin:
            admin.execute("SELECT pg_terminate_backend(%s)", [first])
        # checked out again at once: no ping, so the first statement meets the cut
        with pytest.raises(OperationalError), db.read_conn() as c:
            c.execute(text("SELECT 1"))
    finally:
        db.dispose()
