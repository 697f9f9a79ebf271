"""The bounds of every number that names a row or a place in a log, in one place.

Ids, version numbers, log positions and acknowledged sequence numbers are 32-bit
``INTEGER`` columns: a larger number cannot name anything, SQLite raises
``OverflowError`` for one past 2⁶³ and PostgreSQL refuses one past 2³¹. So every path,
query, body and header field that carries one uses these aliases, and a number outside
the range is a 422 that says where, never a 500 from the database driver.
"""

from __future__ import annotations

from typing import Annotated

import annotated_types as at
from pydantic import StringConstraints, TypeAdapter

from server.db.models import MAX_ID

# Plain constraints rather than ``Field(...)``: FastAPI would read a ``FieldInfo`` in
# ``Annotated`` as the parameter's kind, these it passes on to pydantic wherever the alias
# is used (path, query or body), and the OpenAPI document shows them as minimum/maximum.
Id = Annotated[int, at.Interval(ge=1, le=MAX_ID)]
"""A row id or a version number: 1 … 2³¹−1."""

Position = Annotated[int, at.Interval(ge=0, le=MAX_ID)]
"""A place in a session's log (``after``, ``Last-Event-ID``) or an act's ``seq``:
0 … 2³¹−1."""

SessionId = Annotated[str, StringConstraints(min_length=1, max_length=64,
                                             pattern=r"^[A-Za-z0-9_-]+$")]
"""A session id (``secrets.token_urlsafe``: letters, digits, ``-`` and ``_``); anything else
(a NUL, which PostgreSQL cannot even compare, or a megabyte) names no session."""

PolicyRef = Annotated[str, StringConstraints(min_length=1, max_length=200,
                                             pattern=r"^[^\x00]*$")]
"""A policy named by id or name (``?policy=``)."""

SESSION_ID: TypeAdapter[str] = TypeAdapter(SessionId)
POLICY_REF: TypeAdapter[str] = TypeAdapter(PolicyRef)
"""The aliases' checks, for a route that reads its own parameters (``server.api.hot_routes``)."""


def in_range(digits: str) -> bool:
    """Whether ASCII decimal ``digits`` are a number of at most ``MAX_ID`` (without building a
    huge integer from a hostile string)."""
    return len(digits) <= len(str(MAX_ID)) and int(digits) <= MAX_ID
