"""Chat turns read their own parameters.

FastAPI's request handling (a ``Request``, the dependency solver, the body's and each
parameter's validation) was about 13 % of a chat turn's server time, more than the
interpreter's. A turn route keeps its declared FastAPI endpoint, which is the OpenAPI
contract and handles every request the fast reading does not take; the fast reading
takes the common, well-formed request (a JSON body that its model accepts, parameters
within their declared bounds) and calls the same function the endpoint calls. So an
answer never depends on which reading ran: a refusal of the request's shape is always
FastAPI's own, and a refusal of its meaning (401, 404, 409, 429) is the shared
function's ``ApiError``, rendered by the app's handler either way.
"""

from __future__ import annotations

import re
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any, TypeVar
from urllib.parse import parse_qsl

from fastapi import Response
from pydantic import BaseModel, TypeAdapter, ValidationError
from starlette.types import Scope

from server.bodies import BodyError, parse_json
from server.deps import Services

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
    """Give an endpoint a fast reading (``ApiRoute`` looks for it)."""

    def mark(endpoint: Callable[..., Any]) -> Callable[..., Any]:
        endpoint.__dict__["fast_reader"] = reader
        return endpoint

    return mark


def fast_reader(endpoint: Callable[..., Any]) -> Fast | None:
    reader: Fast | None = getattr(endpoint, "fast_reader", None)
    return reader
