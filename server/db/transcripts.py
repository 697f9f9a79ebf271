"""A transcript set's rows: written in batches, read back in pages (by position)."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from itertools import islice
from typing import Any

from sqlalchemy import delete, select
from sqlalchemy.orm import Session

from server.db.engine import Database
from server.db.models import TRANSCRIPTS

PAGE = 500
"""Transcripts per page read (and per batch written): a page of STAR-length conversations is
a few megabytes, and 10 000 transcripts are 20 queries."""


def add(s: Session, set_id: int, transcripts: Iterable[dict[str, Any]]) -> int:
    """Insert ``transcripts`` (the core's JSON form) in order, ``PAGE`` at a time; how many."""
    items = iter(transcripts)
    position = 0
    while batch := list(islice(items, PAGE)):
        s.execute(TRANSCRIPTS.insert(), [{"set_id": set_id, "position": position + i, "data": d}
                                         for i, d in enumerate(batch)])
        position += len(batch)
    return position


def page(s: Session, set_id: int, start: int, size: int = PAGE) -> list[dict[str, Any]]:
    """The transcripts at positions ``start`` onwards, at most ``size`` of them."""
    rows = s.execute(select(TRANSCRIPTS.c.data)
                     .where(TRANSCRIPTS.c.set_id == set_id, TRANSCRIPTS.c.position >= start)
                     .order_by(TRANSCRIPTS.c.position).limit(size))
    return [r[0] for r in rows]


def pages(db: Database, set_id: int, size: int = PAGE) -> Iterator[list[dict[str, Any]]]:
    """Every transcript of a set, a page per read transaction (none held between pages)."""
    start = 0
    while True:
        with db.read() as s:
            found = page(s, set_id, start, size)
        if not found:
            return
        yield found
        start += len(found)


def remove(s: Session, set_id: int) -> None:
    """Delete a set's rows (the foreign key cascades too; SQLite only with its pragma on)."""
    s.execute(delete(TRANSCRIPTS).where(TRANSCRIPTS.c.set_id == set_id))
