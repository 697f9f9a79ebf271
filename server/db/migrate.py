"""Apply the Alembic migrations (configured here, no alembic.ini needed).

A server starting on a database that is already at the head revision (every start but
the first after an upgrade) does not import Alembic at all: that import was about a tenth
of the time a server took to be ready.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sqlalchemy import Connection, Engine, inspect, text

if TYPE_CHECKING:
    from alembic.config import Config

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
    from alembic.config import Config

    cfg = Config()
    cfg.set_main_option("script_location", str(migrations_dir()))
    return cfg


def upgrade(engine: Engine, revision: str = "head") -> None:
    """Bring the database schema up to ``revision`` inside one connection."""
    if revision == "head" and at_head(engine):
        return
    from alembic import command

    _migrate(engine, command.upgrade, revision)


def downgrade(engine: Engine, revision: str) -> None:
    """Take the database schema back to ``revision`` (same care as ``upgrade``)."""
    from alembic import command

    _migrate(engine, command.downgrade, revision)


_REVISION = re.compile(r"^(down_revision|revision)\s*(?::[^=]*)?=\s*['\"]([^'\"]+)['\"]",
                       re.MULTILINE)


def script_head() -> str | None:
    """The head revision of the scripts, read from their ``revision`` and
    ``down_revision`` lines: the one revision no other script revises. ``None`` when that is
    not one revision (a branch, or a script written another way): Alembic decides then."""
    revisions: set[str] = set()
    revised: set[str] = set()
    for script in (migrations_dir() / "versions").glob("*.py"):
        for kind, value in _REVISION.findall(script.read_text(encoding="utf-8")):
            (revisions if kind == "revision" else revised).add(value)
    heads = revisions - revised
    return heads.pop() if len(heads) == 1 else None


def at_head(engine: Engine) -> bool:
    """Whether the database's recorded revision is the scripts' head."""
    head = script_head()
    if head is None:
        return False
    with engine.connect() as conn:
        if not inspect(conn).has_table("alembic_version"):
            return False
        found = conn.execute(text("SELECT version_num FROM alembic_version")).scalars().all()
    return found == [head]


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
