"""Apply the Alembic migrations (configured here, no alembic.ini needed)."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from alembic import command
from alembic.config import Config
from sqlalchemy import Connection, Engine, text

# A fixed key so that server processes starting together migrate one at a time.
_ADVISORY_LOCK = 4_242_017


def migrations_dir() -> Path:
    """Alembic's scripts: ``DMPL_MIGRATIONS_DIR``, else ``server/migrations`` of an installed
    package (the wheel ships the repository's top-level ``migrations/`` there), else the
    checkout's ``migrations/``."""
    env = os.environ.get("DMPL_MIGRATIONS_DIR")
    if env:
        return Path(env)
    server = Path(__file__).resolve().parents[1]
    packaged = server / "migrations"
    if (packaged / "env.py").is_file():
        return packaged
    return server.parent / "migrations"


def alembic_config() -> Config:
    cfg = Config()
    cfg.set_main_option("script_location", str(migrations_dir()))
    return cfg


def upgrade(engine: Engine, revision: str = "head") -> None:
    """Bring the database schema up to ``revision`` inside one connection."""
    _migrate(engine, command.upgrade, revision)


def downgrade(engine: Engine, revision: str) -> None:
    """Take the database schema back to ``revision`` (same care as ``upgrade``)."""
    _migrate(engine, command.downgrade, revision)


def _migrate(engine: Engine, step: Callable[[Config, str], None], revision: str) -> None:
    cfg = alembic_config()
    with engine.connect() as conn:
        postgres = engine.dialect.name == "postgresql"
        sqlite = engine.dialect.name == "sqlite"
        if sqlite:
            # A migration that recreates a table (SQLite's way to alter a column) drops
            # the old one, and with foreign keys on, the drop would cascade into the
            # log. The pragma only works outside a transaction, hence the raw connection.
            _raw(conn).execute("PRAGMA foreign_keys=OFF")
        if postgres:
            conn.execute(text("SELECT pg_advisory_lock(:k)"), {"k": _ADVISORY_LOCK})
            conn.commit()
        try:
            cfg.attributes["connection"] = conn
            step(cfg, revision)
            conn.commit()
        finally:
            if sqlite:
                conn.commit()
                _raw(conn).execute("PRAGMA foreign_keys=ON")
            if postgres:
                conn.execute(text("SELECT pg_advisory_unlock(:k)"), {"k": _ADVISORY_LOCK})
                conn.commit()


def _raw(conn: Connection) -> Any:
    return conn.connection.dbapi_connection
