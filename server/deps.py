"""What the routers share: the services container and the auth dependency."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated

from fastapi import Depends, Header, Request

from server._core import ProgramCache
from server.auth import TokenCheck
from server.db.engine import Database
from server.errors import ApiError
from server.limits import RateLimiter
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


async def require_token(
    svc: Svc, authorization: Annotated[str | None, Header()] = None
) -> None:
    if not svc.tokens.accepts(authorization):
        raise unauthorized()
