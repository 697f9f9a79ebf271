"""Response shapes the routers share, and the error responses each route declares.

Response models allow fields they do not name (``extra="allow"``): a field a later change
adds reaches clients before its model names it, and the OpenAPI document says so
(``additionalProperties``). What a model names is what every answer has.
"""

from __future__ import annotations

import json
from typing import Any

import orjson
from fastapi import Response
from pydantic import BaseModel, ConfigDict, Field


class Out(BaseModel):
    """Base of response models."""

    model_config = ConfigDict(extra="allow")


class ErrorItem(Out):
    """One problem: where (``pointer``, ``in``, ``line``/``column``, ``file``) and why."""

    pointer: str = Field(description="JSON Pointer into the body (or the document), '' for "
                         "the whole; in a path, query or header parameter when 'in' is set.")
    message: str
    code: str = Field(description="e.g. invalid, malformed_json, not_found, conflict, "
                      "too_large, rate_limited, unauthorized, session_ended, bad_transcript.")
    suggestion: str | None = None
    # ``in`` is a keyword: the alias names the JSON field.
    in_: str | None = Field(default=None, alias="in",
                            description="path, query or header, for a parameter's error.")
    line: int | None = None
    column: int | None = None
    file: str | None = None


class ErrorBody(Out):
    """The one error shape of the API."""

    errors: list[ErrorItem]
    error_count: int | None = Field(default=None, description="Present when the list was cut "
                                    "(DMPL_MAX_ERRORS): how many problems there were.")


class Issue(Out):
    """A validation error or warning of a document, at its JSON Pointer."""

    pointer: str
    message: str
    code: str
    suggestion: str | None = None


class ValidationReport(Out):
    valid: bool
    errors: list[Issue]
    warnings: list[Issue]
    error_count: int | None = Field(default=None, description="Present when 'errors' was cut.")
    warning_count: int | None = Field(default=None,
                                      description="Present when 'warnings' was cut.")


class LogEntry(Out):
    """An entry of a session's log (docs/server.md, "The log"): ``type`` says which, and
    its fields follow. Entries handed over live may carry no ``id`` yet."""

    type: str = Field(description="start, input, act, cancelled, error, diagnostic, end, ack, "
                      "recovered, plan, replan, warning or turn.")
    id: int | None = None
    input_id: int | None = None
    seq: int | None = None
    payload: Any = None
    pointer: str | None = None
    delivery: str | None = Field(default=None, description="Acts read from the log: pending, "
                                 "delivered, acknowledged or cancelled.")


_WHY = {
    400: "A request the server cannot read (e.g. a form it cannot parse).",
    401: "Missing or wrong bearer token.",
    404: "No such resource.",
    409: "Conflicts with the resource's state (a taken name, an ended session or job).",
    413: "The body (or the document in it) is over the size limit.",
    422: "The request's shape, a value in it, or the document is invalid: each error's "
         "pointer says where.",
    429: "Too many requests from this client, or too many live sessions; see Retry-After.",
    503: "The database is unavailable; retry after Retry-After.",
}
_RETRY = {"Retry-After": {"description": "Seconds to wait before retrying.",
                          "schema": {"type": "integer"}}}
_AUTH = {"WWW-Authenticate": {"description": "Bearer", "schema": {"type": "string"}}}


def errors(*codes: int) -> dict[int | str, dict[str, Any]]:
    """The ``responses`` of a route that can answer ``codes`` (each in the error shape)."""
    out: dict[int | str, dict[str, Any]] = {}
    for code in sorted({*codes, 503}):
        entry: dict[str, Any] = {"model": ErrorBody, "description": _WHY[code]}
        if code in (429, 503):
            entry["headers"] = _RETRY
        elif code == 401:
            entry["headers"] = _AUTH
        out[code] = entry
    return out


def sse(description: str) -> dict[int | str, dict[str, Any]]:
    """The 200 response of a server-sent event stream."""
    return {200: {"description": description,
                  "content": {"text/event-stream": {"schema": {"type": "string"}}}}}


def hot_json(content: Any, status_code: int = 200) -> Response:
    """A JSON answer of the turn path (an input, a chat message, a start), written as it is.

    Its route still declares the response model, which documents the shape; the contract test
    checks real answers against it. Validating the runtime's own output into the model and
    serializing it again cost ≈ 57 µs a turn (≈ 22 µs with ``dict[str, Any]``); orjson ≈ 6 µs.
    ``json`` writes what orjson cannot: integers past 64 bits, which DMPL values may hold.
    """
    try:
        body = orjson.dumps(content)
    except TypeError:
        body = json.dumps(content, ensure_ascii=False, separators=(",", ":")).encode()
    return Response(body, status_code=status_code, media_type="application/json")
