"""The schema's migrations: they keep existing data, and they ship inside the package."""

from __future__ import annotations

import tomllib
from datetime import UTC, datetime
from pathlib import Path

from setuptools import find_packages
from sqlalchemy import text

from server.db.engine import make_engine
from server.db.migrate import downgrade, migrations_dir, upgrade

ROOT = Path(__file__).resolve().parents[2]
NOW = datetime(2026, 1, 1, tzinfo=UTC)


def _count(conn: object, table: str) -> int:
    return int(conn.execute(text(f"SELECT count(*) FROM {table}")).scalar_one())  # type: ignore[attr-defined]


def test_upgrade_from_0001_keeps_sessions_and_their_log(db_url: str) -> None:
    engine = make_engine(db_url)
    try:
        upgrade(engine, "0001")
        with engine.begin() as conn:
            conn.execute(text(
                "INSERT INTO policies (id, name, public, latest_version, created_at, updated_at)"
                " VALUES (1, 'p', false, 1, :t, :t)"), {"t": NOW})
            conn.execute(text(
                "INSERT INTO sessions (id, policy_id, version, seed, status, ack_mode,"
                " acked_seq, settled_seq, last_act_seq, turns, last_event, created_at,"
                " updated_at) VALUES ('s1', 1, 1, 0, 'suspended', false, 0, 0, 1, 1, 2, :t, :t)"),
                {"t": NOW})
            for n in (1, 2):
                conn.execute(text(
                    "INSERT INTO session_events (session_id, id, type, data, created_at)"
                    " VALUES ('s1', :n, 'act', '{}', :t)"), {"n": n, "t": NOW})
            conn.execute(text("INSERT INTO synthesis_jobs (id, status, params, created_at,"
                              " updated_at) VALUES (1, 'done', '{}', :t, :t)"), {"t": NOW})
        upgrade(engine)
        with engine.connect() as conn:
            # Recreating `sessions` (SQLite's way to alter a column) must not cascade.
            assert _count(conn, "sessions") == 1 and _count(conn, "session_events") == 2
            row = conn.execute(text("SELECT policy_id, document_hash FROM sessions")).one()
            assert tuple(row) == (1, None)
            job = conn.execute(text("SELECT progress, cancel_requested FROM synthesis_jobs")).one()
            assert (float(job[0]), bool(job[1])) == (0.0, False)
        downgrade(engine, "0001")
        with engine.connect() as conn:
            assert _count(conn, "session_events") == 2
            columns = list(conn.execute(text("SELECT * FROM sessions")).keys())
            assert "document_hash" not in columns and "policy_id" in columns
    finally:
        engine.dispose()


def test_migrations_ship_inside_the_package() -> None:
    assert migrations_dir() == ROOT / "server" / "migrations"
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    include = config["tool"]["setuptools"]["packages"]["find"]["include"]
    packages = find_packages(str(ROOT), include=include)
    assert {"server.migrations", "server.migrations.versions"} <= set(packages)
    versions = sorted(p.name for p in (migrations_dir() / "versions").glob("0*.py"))
    assert versions[:2] == ["0001_initial_schema.py", "0002_drafts_and_jobs.py"]
    assert (migrations_dir() / "env.py").is_file()
