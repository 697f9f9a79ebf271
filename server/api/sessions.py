"""Running policies: sessions, their input, log, live stream and acknowledgements."""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Header, Query, Request, Response
from fastapi.responses import StreamingResponse
from pydantic import BaseModel, ConfigDict, Field, model_validator

from server.api.policies import check_document
from server.db import sessions as reads
from server.deps import Services, Svc, require_token
from server.errors import ApiError, not_found
from server.runtime._start import PolicyMissing
from server.runtime._state_cap import StateTooLarge
from server.runtime._store import SessionEnded, SessionGone
from server.runtime._turn import TurnResult
from server.runtime.actor import ActorClosed

router = APIRouter(prefix="/api/sessions", tags=["sessions"],
                   dependencies=[Depends(require_token)])


class SessionCreate(BaseModel):
    """A stored policy (``policy_id``, ``version``?) or a draft ``document``."""

    model_config = ConfigDict(extra="forbid")
    policy_id: int | None = None
    version: int | None = Field(default=None, ge=1)
    document: Any = Field(default=None, description="A draft: validated, stored by hash.")
    seed: int | None = Field(default=None, ge=0, lt=2**31)
    ack: bool = Field(default=False, description="Acts stay pending until acknowledged.")

    @model_validator(mode="after")
    def _one_source(self) -> SessionCreate:
        draft = "document" in self.model_fields_set
        if draft == (self.policy_id is not None):
            raise ValueError("give either 'policy_id' (and 'version'?) or a draft 'document'")
        if draft and self.version is not None:
            raise ValueError("'version' belongs to 'policy_id'; a draft has none")
        return self


class InputBody(BaseModel):
    model_config = ConfigDict(extra="forbid")
    text: str | None = Field(default=None, max_length=10_000)
    intent: str | None = Field(default=None, max_length=200)

    @model_validator(mode="after")
    def _one_of(self) -> InputBody:
        if self.text is None and self.intent is None:
            raise ValueError("an input needs 'text' or 'intent' (or both)")
        return self


class AckBody(BaseModel):
    model_config = ConfigDict(extra="forbid")
    seq: int = Field(ge=0)


async def _guard(svc: Services, coro: Any, session_id: str) -> Any:
    try:
        return await coro
    except SessionGone:
        raise not_found("session", session_id) from None
    except SessionEnded:
        raise ApiError(409, "the session has ended; it takes no more input",
                       code="session_ended") from None
    except ActorClosed:
        raise ApiError(409, "the session was deleted or the server is stopping",
                       code="session_closed") from None


def turn_response(result: TurnResult) -> dict[str, Any]:
    if result.outcome == "rejected":
        raise ApiError(409, "the session ended before this input was processed",
                       code="session_ended")
    return {"status": result.status, "outcome": result.outcome, "input_id": result.input_id,
            "events": result.events}


async def submit_input(svc: Services, session_id: str, text: str | None,
                       intent: str | None) -> TurnResult:
    wait = svc.limiter.take(session_id)
    if wait is not None:
        raise ApiError(429, f"too many inputs for this session; retry in {wait:.2f}s",
                       code="rate_limited", headers={"Retry-After": str(max(1, round(wait)))})
    result: TurnResult = await _guard(svc, svc.runtime.submit(session_id, text, intent),
                                      session_id)
    return result


@router.post("", status_code=201)
async def create_session(body: SessionCreate, svc: Svc) -> dict[str, Any]:
    draft = "document" in body.model_fields_set
    if draft:
        await svc.runtime.io(check_document, svc, body.document)
    try:
        started = await svc.runtime.start(body.policy_id, body.version, body.seed,
                                          ack_mode=body.ack,
                                          draft=body.document if draft else None)
    except PolicyMissing as exc:
        raise ApiError(404, exc.what, code="not_found", pointer="/policy_id") from None
    except StateTooLarge as exc:
        raise ApiError(422, exc.entry["message"], code="state_too_large") from None
    return {**started.row, "events": started.events}


@router.get("")
async def list_sessions(
    svc: Svc, policy_id: int | None = None, limit: Annotated[int, Query(ge=1, le=1000)] = 100
) -> list[dict[str, Any]]:
    return await svc.runtime.io(reads.list_sessions, svc.db, policy_id, limit)


@router.post("/{session_id}/input")
async def post_input(session_id: str, body: InputBody, svc: Svc) -> dict[str, Any]:
    return turn_response(await submit_input(svc, session_id, body.text, body.intent))


@router.get("/{session_id}")
async def get_session(session_id: str, svc: Svc) -> dict[str, Any]:
    out: dict[str, Any] = await _guard(
        svc, svc.runtime.io(reads.details, svc.db, svc.programs, session_id), session_id
    )
    out["live"] = session_id in svc.runtime.actors
    return out


@router.get("/{session_id}/events")
async def get_events(
    session_id: str, svc: Svc, after: Annotated[int, Query(ge=0)] = 0,
    limit: Annotated[int, Query(ge=1, le=10_000)] = 1000,
) -> dict[str, Any]:
    out: dict[str, Any] = await _guard(
        svc, svc.runtime.io(reads.events_after, svc.db, session_id, after, limit), session_id
    )
    return out


@router.post("/{session_id}/ack")
async def ack(session_id: str, body: AckBody, svc: Svc) -> dict[str, Any]:
    try:
        acked = await _guard(svc, svc.runtime.ack(session_id, body.seq), session_id)
    except ValueError as exc:
        raise ApiError(422, str(exc), code="invalid", pointer="/seq") from None
    return {"acked_seq": acked}


@router.delete("/{session_id}", status_code=204)
async def delete_session(session_id: str, svc: Svc) -> Response:
    if not await svc.runtime.delete(session_id):
        raise not_found("session", session_id)
    return Response(status_code=204)


def _sse(entry: dict[str, Any]) -> str:
    return f"id: {entry['id']}\ndata: {json.dumps(entry, separators=(',', ':'))}\n\n"


@router.get("/{session_id}/stream")
async def stream(
    session_id: str, request: Request, svc: Svc,
    after: Annotated[int | None, Query(ge=0)] = None,
    last_event_id: Annotated[str | None, Header()] = None,
) -> StreamingResponse:
    """Server-sent events: the log after ``after`` (or Last-Event-ID), then live entries,
    each exactly once and in log order (whichever process wrote them)."""
    start = after if after is not None else (
        int(last_event_id) if last_event_id and last_event_id.isdigit() else None
    )
    sub = svc.runtime.bus.subscribe(session_id)
    try:
        page = await _guard(
            svc, svc.runtime.io(reads.events_after, svc.db, session_id,
                                  start if start is not None else 0, 10_000), session_id)
    except BaseException:
        sub.close()
        raise
    backlog = page["events"] if start is not None else []
    last = page["last_event"]
    svc.runtime.bus.seen(session_id, last)

    async def gen() -> AsyncIterator[str]:
        nonlocal last
        try:
            yield ": stream of session events\n\n"
            for entry in backlog:
                yield _sse(entry)
            while True:
                try:
                    entry = await asyncio.wait_for(sub.queue.get(), timeout=15)
                except TimeoutError:
                    if await request.is_disconnected():
                        return
                    yield ": keep-alive\n\n"
                    continue
                if entry is None:
                    yield "event: closed\ndata: {}\n\n"
                    return
                if entry["id"] > last + 1:
                    # A hole (log ids are dense): this stream joined while the bus was
                    # catching up, or its queue overflowed. The log has it all.
                    while True:
                        try:
                            page = await svc.runtime.io(reads.events_after, svc.db,
                                                        session_id, last, 10_000)
                        except SessionGone:
                            yield "event: closed\ndata: {}\n\n"
                            return
                        for entry in page["events"]:
                            yield _sse(entry)
                            last = entry["id"]
                        if len(page["events"]) < 10_000:
                            break
                elif entry["id"] == last + 1:
                    last = entry["id"]
                    yield _sse(entry)
        finally:
            sub.close()

    return StreamingResponse(gen(), media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
