"""Chat turns read their own parameters.

FastAPI's routing and request handling (matching through the included routers, a
``Request``, the dependency solver, the body's and each parameter's validation) was
about a third of the app's CPU for a chat turn, more than the interpreter's. A turn
route keeps its declared FastAPI endpoint, which is the OpenAPI contract and handles
every request the fast reading does not take; ``HotRoutes``, a middleware inside the
body limit and CORS, gives the common, well-formed request (a JSON body that its model
accepts, parameters within their declared bounds) to the route's fast reading, which
calls the same function the endpoint calls. So an answer never depends on which
reading ran: a refusal of the request's shape is always FastAPI's own, and any other
(401, 404, 409, 429, 503) is the shared function's exception, answered by the app's
own handlers (``server.errors.response_for``).
"""

from __future__ import annotations

import re
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any, TypeVar
from urllib.parse import parse_qsl

from fastapi import Request, Response
from fastapi.routing import APIRoute, APIRouter
from pydantic import BaseModel, TypeAdapter, ValidationError
from starlette.types import ASGIApp, Receive, Scope, Send

from server.bodies import BodyError, parse_json
from server.deps import Services
from server.errors import response_for
from server.limits import replayed

M = TypeVar("M", bound=BaseModel)

_JSON = re.compile(r"application/json(\s*;\s*charset=\"?utf-8\"?)?", re.IGNORECASE)


@dataclass(slots=True)
class HotCall:
    """One request as the fast reading sees it: bytes, not framework objects."""

    scope: Scope
    body: bytes

    @property
    def services(self) -> Services:
        services: Services = self.scope["app"].state.services
        return services

    def path(self, name: str) -> str:
        value: str = self.scope["path_params"][name]
        return value

    def header(self, name: bytes) -> str | None:
        """The first ``name`` header (lower case), as FastAPI's ``Header()`` reads it."""
        for key, value in self.scope["headers"]:
            if key == name:
                return str(value.decode("latin-1"))
        return None

    def query(self, name: str) -> str | None:
        """The last ``name`` parameter, as FastAPI's ``Query()`` reads it."""
        found = None
        for key, value in parse_qsl(self.scope["query_string"].decode("latin-1"),
                                    keep_blank_values=True):
            if key == name:
                found = value
        return found

    def client(self) -> str:
        client = self.scope.get("client")
        return str(client[0]) if client else "unknown"

    def model(self, cls: type[M]) -> M | None:
        """The body as ``cls``, or ``None`` when the declared endpoint should answer."""
        if not _JSON.fullmatch(self.header(b"content-type") or ""):
            return None
        try:
            return cls.model_validate(parse_json(self.body))
        except (BodyError, ValidationError):
            return None


Fast = Callable[[HotCall], Awaitable[Response | None]]
"""A route's fast reading: the answer, or ``None`` (decided before it does anything) when
the declared endpoint is to read the request."""


def valid(adapter: TypeAdapter[Any], value: object) -> bool:
    """Whether ``value`` passes the declared parameter type ``adapter`` checks."""
    try:
        adapter.validate_python(value)
    except ValidationError:
        return False
    return True


def fast(reader: Fast) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Give an endpoint a fast reading (``HotRoutes`` finds it on the endpoint)."""

    def mark(endpoint: Callable[..., Any]) -> Callable[..., Any]:
        endpoint.__dict__["fast_reader"] = reader
        return endpoint

    return mark


def fast_reader(endpoint: Callable[..., Any]) -> Fast | None:
    reader: Fast | None = getattr(endpoint, "fast_reader", None)
    return reader


class HotRoutes:
    """ASGI middleware: a request to a route with a fast reading is tried through it."""

    def __init__(self, app: ASGIApp, routers: list[APIRouter]) -> None:
        self.app = app
        self.routes: list[tuple[re.Pattern[str], str, Fast]] = []
        for router in routers:  # (their own routes: an app's are FastAPI's include records)
            for route in router.routes:
                reader = fast_reader(route.endpoint) if isinstance(route, APIRoute) else None
                if reader is not None:
                    assert isinstance(route, APIRoute)
                    self.routes.extend((route.path_regex, method, reader)
                                       for method in route.methods or ())

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            for regex, method, reader in self.routes:
                if scope["method"] == method:
                    found = regex.match(scope["path"])
                    if found is not None:
                        await self._read(reader, found.groupdict(), scope, receive, send)
                        return
        await self.app(scope, receive, send)

    async def _read(self, reader: Fast, path_params: dict[str, str], scope: Scope,
                    receive: Receive, send: Send) -> None:
        body = await _read_body(receive)
        scope = {**scope, "path_params": path_params}
        try:
            response = await reader(HotCall(scope, body))
        except Exception as exc:
            response = await response_for(Request(scope), exc)
        if response is None:
            await self.app(scope, replayed(body, receive), send)
            return
        await response(scope, receive, send)


async def _read_body(receive: Receive) -> bytes:
    """The whole body (``server.limits.BodyLimit``, outside, bounds it)."""
    chunks: list[bytes] = []
    more = True
    while more:
        message = await receive()
        if message["type"] != "http.request":
            break
        chunks.append(message.get("body", b""))
        more = message.get("more_body", False)
    return chunks[0] if len(chunks) == 1 else b"".join(chunks)
