"""The one error shape of the API: ``{"errors": [{"pointer", "message", "code", ...}]}``."""

from __future__ import annotations

import json
import logging
import sqlite3
from collections.abc import Awaitable, Callable
from typing import Any

from fastapi import FastAPI, Request, Response
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import IntegrityError, OperationalError
from starlette.exceptions import HTTPException as StarletteHTTPException

log = logging.getLogger("server")


class ApiError(Exception):
    """An expected failure, answered with ``status`` and a list of located errors."""

    def __init__(
        self,
        status: int,
        message: str,
        *,
        code: str = "error",
        pointer: str = "",
        errors: list[dict[str, Any]] | None = None,
        headers: dict[str, str] | None = None,
    ) -> None:
        super().__init__(message)
        self.status = status
        self.errors = errors or [{"pointer": pointer, "message": message, "code": code}]
        self.headers = headers


def not_found(what: str, ident: object) -> ApiError:
    return ApiError(404, f"no {what} with id {ident!r}", code="not_found")


def _line_col(body: bytes, pos: int) -> tuple[int, int]:
    head = body[:pos].decode("utf-8", "replace")
    line = head.count("\n") + 1
    return line, pos - (head.rfind("\n") + 1) + 1


def _pointer(loc: tuple[Any, ...]) -> str:
    parts = [str(p).replace("~", "~0").replace("/", "~1") for p in loc[1:]]
    return "/" + "/".join(parts) if parts else ""


def body_error(exc: json.JSONDecodeError) -> dict[str, Any]:
    """The error item of a body that did not parse (``server.bodies``): ``malformed_json``
    with its line and column, or ``invalid`` at the pointer of a value that cannot be kept."""
    pointer = getattr(exc, "pointer", None)
    if pointer is not None:
        return {"pointer": pointer, "message": exc.msg, "code": "invalid"}
    return {"pointer": "", "code": "malformed_json",
            "message": f"malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"}


def _max_errors(request: Request) -> int:
    services = getattr(request.app.state, "services", None)
    return services.settings.max_errors if services is not None else 100


def capped(errors: list[dict[str, Any]], limit: int, key: str = "errors") -> dict[str, Any]:
    """``{key: the first limit items}``, and ``{key[:-1]}_count`` with the whole count when
    the list was cut: a 150 000-row upload of bad rows is a short answer, not a 23 MB one."""
    out: dict[str, Any] = {key: errors[:limit]}
    if len(errors) > limit:
        out[f"{key[:-1]}_count"] = len(errors)
    return out


async def _validation_errors(request: Request, exc: RequestValidationError) -> JSONResponse:
    if isinstance(exc.__cause__, json.JSONDecodeError):
        return JSONResponse({"errors": [body_error(exc.__cause__)]}, status_code=422)
    errors: list[dict[str, Any]] = []
    for err in exc.errors():
        loc = tuple(err.get("loc", ()))
        if err.get("type") == "json_invalid":  # a body read by another parser (not expected)
            pos = loc[1] if len(loc) > 1 and isinstance(loc[1], int) else 0
            line, col = _line_col(await request.body(), pos)
            reason = (err.get("ctx") or {}).get("error", "invalid JSON")
            errors.append(
                {
                    "pointer": "",
                    "message": f"malformed JSON at line {line} column {col}: {reason}",
                    "code": "malformed_json",
                }
            )
            continue
        where = loc[0] if loc else "body"
        item = {"pointer": _pointer(loc), "message": err.get("msg", "invalid"), "code": "invalid"}
        if where != "body":
            item["in"] = str(where)
            item["pointer"] = "/" + "/".join(str(p) for p in loc[1:])
        errors.append(item)
    return JSONResponse(capped(errors, _max_errors(request)), status_code=422)


async def _api_error(request: Request, exc: ApiError) -> JSONResponse:
    return JSONResponse(capped(exc.errors, _max_errors(request)), status_code=exc.status,
                        headers=exc.headers)


async def _http_error(_request: Request, exc: StarletteHTTPException) -> JSONResponse:
    detail = exc.detail if isinstance(exc.detail, str) else json.dumps(exc.detail)
    code = {404: "not_found", 405: "method_not_allowed", 401: "unauthorized"}.get(
        exc.status_code, "error"
    )
    return JSONResponse(
        {"errors": [{"pointer": "", "message": detail, "code": code}]},
        status_code=exc.status_code,
        headers=getattr(exc, "headers", None),
    )


async def _integrity(_request: Request, _exc: IntegrityError) -> JSONResponse:
    # A concurrent request won a uniqueness race; nothing of this request was written.
    msg = "conflicts with a record written concurrently; retry"
    return JSONResponse(
        {"errors": [{"pointer": "", "message": msg, "code": "conflict"}]}, status_code=409
    )


async def _db_down(_request: Request, exc: OperationalError | sqlite3.OperationalError,
                   ) -> JSONResponse:
    log.error("database error: %s", exc)
    return JSONResponse(
        {"errors": [{"pointer": "", "message": "the database is unavailable; retry",
                     "code": "unavailable"}]},
        status_code=503, headers={"Retry-After": "1"},
    )


async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unexpected error on %s %s", request.method, request.url.path, exc_info=exc)
    return JSONResponse(
        {"errors": [{"pointer": "", "message": "internal error", "code": "internal"}]},
        status_code=500,
    )


Handler = Callable[[Request, Any], Awaitable[Response]]

HANDLERS: dict[type[Exception], Handler] = {
    RequestValidationError: _validation_errors,
    ApiError: _api_error,
    StarletteHTTPException: _http_error,
    IntegrityError: _integrity,
    OperationalError: _db_down,
    sqlite3.OperationalError: _db_down,  # the event loop's own connection (server.db.inline)
    Exception: _unexpected,
}
"""Every exception's answer, by class (the nearest class in the exception's MRO wins)."""


def install(app: FastAPI) -> None:
    for cls, handler in HANDLERS.items():
        app.add_exception_handler(cls, handler)


async def response_for(request: Request, exc: Exception) -> Response:
    """The answer the app's handlers give ``exc``, for code that runs outside them
    (``server.api.hot_routes``)."""
    for cls in type(exc).__mro__:
        handler = HANDLERS.get(cls)
        if handler is not None:
            return await handler(request, exc)
    raise exc
