"""Content-addressed documents: the drafts that sessions run on."""

from __future__ import annotations

from typing import Any

from sqlalchemy import Connection, select
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session

from server.db.models import DocumentRow, utcnow


def store(s: Session | Connection, digest: str, document: Any) -> None:
    """Store ``document`` under ``digest`` unless it is there (concurrent stores are fine)."""
    name = s.dialect.name if isinstance(s, Connection) else s.get_bind().dialect.name
    dialect = postgresql if name == "postgresql" else sqlite
    table = DocumentRow.__table__
    s.execute(
        dialect.insert(table)
        .values(hash=digest, document=document, created_at=utcnow())
        .on_conflict_do_nothing(index_elements=["hash"])
    )


def get(s: Session | Connection, digest: str) -> Any:
    """The document stored under ``digest``, or ``None``."""
    return s.scalar(select(DocumentRow.document).where(DocumentRow.hash == digest))
