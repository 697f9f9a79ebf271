"""Transcript sets: stored inputs for synthesis."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Depends, Response
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy import select

from server.db.models import TranscriptSet, iso
from server.deps import Svc, require_token
from server.errors import ApiError, not_found

router = APIRouter(prefix="/api/transcripts", tags=["transcripts"],
                   dependencies=[Depends(require_token)])


class TranscriptSetBody(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=200)
    transcripts: list[Any] = Field(max_length=100_000)


def _json(t: TranscriptSet, full: bool) -> dict[str, Any]:
    out: dict[str, Any] = {"id": t.id, "name": t.name, "count": len(t.transcripts),
                           "created_at": iso(t.created_at)}
    if full:
        out["transcripts"] = t.transcripts
    return out


@router.post("", status_code=201)
def create(body: TranscriptSetBody, svc: Svc) -> dict[str, Any]:
    with svc.db.write() as s, s.begin():
        if s.scalars(select(TranscriptSet).where(TranscriptSet.name == body.name)).first():
            raise ApiError(409, f"a transcript set named {body.name!r} exists", code="conflict",
                           pointer="/name")
        t = TranscriptSet(name=body.name, transcripts=body.transcripts)
        s.add(t)
        s.flush()
        return _json(t, False)


@router.get("")
def list_sets(svc: Svc) -> list[dict[str, Any]]:
    with svc.db.read() as s:
        return [_json(t, False) for t in s.scalars(select(TranscriptSet).order_by(TranscriptSet.id))]


@router.get("/{set_id}")
def get_set(set_id: int, svc: Svc) -> dict[str, Any]:
    with svc.db.read() as s:
        t = s.get(TranscriptSet, set_id)
        if t is None:
            raise not_found("transcript set", set_id)
        return _json(t, True)


@router.delete("/{set_id}", status_code=204)
def delete_set(set_id: int, svc: Svc) -> Response:
    with svc.db.write() as s, s.begin():
        t = s.get(TranscriptSet, set_id)
        if t is None:
            raise not_found("transcript set", set_id)
        s.delete(t)
    return Response(status_code=204)
