"""What the routers share: the services container and the auth dependency."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from server._core import ProgramCache
from server.auth import TokenCheck
from server.db.engine import Database
from server.errors import ApiError
from server.limits import ClientLimits, LiveCap, RateLimiter
from server.settings import Settings

if TYPE_CHECKING:
    from server.jobs.runner import JobRunner
    from server.runtime.manager import SessionManager


@dataclass
class Services:
    settings: Settings
    db: Database
    tokens: TokenCheck
    programs: ProgramCache
    limiter: RateLimiter
    runtime: SessionManager
    jobs: JobRunner
    client_limits: ClientLimits
    live_cap: LiveCap


async def get_services(request: Request) -> Services:
    # async on purpose: FastAPI runs a plain ``def`` dependency on a worker thread,
    # a thread hop per request for a dictionary lookup.
    services: Services = request.app.state.services
    return services


Svc = Annotated[Services, Depends(get_services)]


def unauthorized() -> ApiError:
    return ApiError(
        401,
        "missing or wrong bearer token (send 'Authorization: Bearer <token>')",
        code="unauthorized",
        headers={"WWW-Authenticate": "Bearer"},
    )


# A security scheme rather than a plain ``Header()`` parameter: the API docs get an
# "Authorize" button, and the header is read straight from the request instead of
# being validated as a parameter on every call.
_bearer = HTTPBearer(auto_error=False, description="the API token: `Authorization: Bearer <token>`")


Bearer = Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)]


def has_token(services: Services, credentials: HTTPAuthorizationCredentials | None) -> bool:
    return credentials is not None and services.tokens.accepts_token(credentials.credentials)


async def require_token(request: Request, credentials: Bearer) -> None:
    services: Services = request.app.state.services
    if credentials is None or not has_token(services, credentials):
        raise unauthorized()
    # Saves record who made them (``author_of``).
    request.state.token_name = services.tokens.name_of(credentials.credentials)


def author_of(request: Request, claimed: str | None) -> str:
    """Who a save is by: the display name the request's token carries, else the name the
    client sent (the studio asks a writer once), else ``"api"``."""
    name = getattr(request.state, "token_name", None)
    if isinstance(name, str) and name:
        return name
    return claimed.strip() if claimed and claimed.strip() else "api"


def client_of(request: Request) -> str:
    """The client's address (uvicorn puts a trusted proxy's ``X-Forwarded-For`` there)."""
    return request.client.host if request.client else "unknown"


def too_many(what: str, wait: float) -> ApiError:
    seconds = max(1, math.ceil(wait))
    return ApiError(429, f"too many {what}; retry in {seconds} s", code="rate_limited",
                    headers={"Retry-After": str(seconds)})


def spend(svc: Services, action: str, client: str) -> None:
    """Take one of ``client``'s ``action`` (``server.limits.ACTIONS``), or raise 429."""
    wait = svc.client_limits.take(action, client)
    if wait is not None:
        raise too_many(action.replace("_", " "), wait)


def rate_limited(action: str) -> Any:
    """A route dependency spending one of the caller's ``action``; after the token check
    (router dependencies run first), so an unknown caller spends nothing."""

    async def check(request: Request) -> None:
        spend(request.app.state.services, action, client_of(request))

    return Depends(check)
