"""Liveness and readiness."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from pydantic import Field
from sqlalchemy import text

from server.api._route import ApiRoute
from server.api._schemas import Out
from server.deps import Services, Svc

router = APIRouter(tags=["health"], route_class=ApiRoute)


def _db_ok(svc: Services) -> bool:
    try:
        with svc.db.read() as s:
            s.execute(text("SELECT 1"))
        return True
    except Exception:
        return False


class Health(Out):
    status: str = Field(description="ok, or unavailable (with status 503).")
    database: str = Field(description="ok or unreachable.")
    live_sessions: int = Field(description="Sessions loaded in this process.")


@router.get("/healthz", response_model=Health,
            responses={503: {"model": Health, "description": "The database is unreachable."}})
async def healthz(svc: Svc) -> Any:
    ok = await svc.runtime.io(_db_ok, svc)
    body = {"status": "ok" if ok else "unavailable", "database": "ok" if ok else "unreachable",
            "live_sessions": svc.runtime.live}
    return JSONResponse(body, status_code=200 if ok else 503)
