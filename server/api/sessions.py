"""Running policies: sessions, their input, log, live stream and acknowledgements."""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Header, Query, Request, Response
from fastapi.responses import StreamingResponse
from pydantic import BaseModel, ConfigDict, Field, model_validator
from pydantic.json_schema import JsonDict

from server.api._ids import SESSION_ID, Id, Position, SessionId, in_range
from server.api._route import ApiRoute
from server.api._schemas import LogEntry, Out, errors, hot_json, sse
from server.api.hot_routes import HotCall, fast, valid
from server.api.policies import check_document
from server.db import policies as policy_repo
from server.db import sessions as reads
from server.deps import (
    Bearer,
    Services,
    Svc,
    client_of,
    has_token,
    require_token,
    spend,
    too_many,
    unauthorized,
)
from server.errors import ApiError, not_found
from server.runtime._start import PolicyMissing
from server.runtime._state_cap import StateTooLarge
from server.runtime._store import SessionEnded, SessionGone
from server.runtime._turn import TurnResult
from server.runtime.actor import ActorClosed

# Every route needs the token, except that a session of a ``public`` policy is open to
# whoever holds its id (the chat widget on a web page): see ``token_or_public_session``.
router = APIRouter(prefix="/api/sessions", tags=["sessions"], route_class=ApiRoute)


async def token_or_public_session(session_id: SessionId, request: Request,
                                  credentials: Bearer) -> None:
    """The token, or a session of a ``public`` policy: a web page's chat widget talks to such
    a policy with no token, and the session id it was given (144 random bits) is its key.
    An unknown session is refused in the same words, so nothing is learned by guessing."""
    services: Services = request.app.state.services
    await check_visitor(services, session_id, has_token(services, credentials))


async def check_visitor(services: Services, session_id: str, token: bool) -> None:
    if not token and not await services.runtime.io(reads.of_public_policy, services.db,
                                                   session_id):
        raise unauthorized()


_TOKEN = [Depends(require_token)]
_VISITOR = [Depends(token_or_public_session)]


# The rule of ``SessionCreate._one_source`` in the schema, so that a client (or a fuzzer)
# reading the OpenAPI document knows it: a stored policy (by id, or by id or name), or a
# draft with no version.
_ONE_SOURCE: JsonDict = {"oneOf": [
    {"title": "StoredPolicy", "required": ["policy_id"],
     "properties": {"policy_id": {"type": "integer"}, "policy": {"type": "null"}},
     "not": {"required": ["document"]}},
    {"title": "PolicyByRef", "required": ["policy"],
     "properties": {"policy": {"type": "string"}, "policy_id": {"type": "null"}},
     "not": {"required": ["document"]}},
    {"title": "Draft", "required": ["document"],
     "properties": {"policy_id": {"type": "null"}, "policy": {"type": "null"},
                    "version": {"type": "null"}}},
]}


class SessionCreate(BaseModel):
    """A stored policy (``policy_id``, ``version``?) or a draft ``document``."""

    model_config = ConfigDict(extra="forbid", json_schema_extra=_ONE_SOURCE)
    policy_id: Id | None = None
    policy: str | None = Field(default=None, min_length=1, max_length=200,
                               description="The policy by id or name (instead of policy_id).")
    version: Id | None = None
    document: Any = Field(default=None, description="A draft: validated, stored by hash.")
    seed: int | None = Field(default=None, ge=0, lt=2**31)
    ack: bool = Field(default=False, description="Acts stay pending until acknowledged.")

    @model_validator(mode="after")
    def _one_source(self) -> SessionCreate:
        draft = "document" in self.model_fields_set
        if self.policy_id is not None and self.policy is not None:
            raise ValueError("give 'policy_id' or 'policy' (an id or a name), not both")
        if draft == (self.policy_id is not None or self.policy is not None):
            raise ValueError("give either 'policy_id' (and 'version'?) or a draft 'document'")
        if draft and self.version is not None:
            raise ValueError("'version' belongs to 'policy_id'; a draft has none")
        return self


class InputBody(BaseModel):
    """What the user said (``text``, ``intent`` or both; semantics §5), or what the backend
    reports (``event``)."""

    # ``_one_of`` in the schema: a text, an intent, both (and not both ``null``), or an event.
    model_config = ConfigDict(extra="forbid", json_schema_extra={"oneOf": [
        {"title": "Text", "required": ["text"], "properties": {"text": {"type": "string"}},
         "not": {"anyOf": [{"required": ["intent"]}, {"required": ["event"]}]}},
        {"title": "Intent", "required": ["intent"],
         "properties": {"intent": {"type": "string"}},
         "not": {"anyOf": [{"required": ["text"]}, {"required": ["event"]}]}},
        {"title": "TextAndIntent", "required": ["text", "intent"],
         "anyOf": [{"properties": {"text": {"type": "string"}}},
                   {"properties": {"intent": {"type": "string"}}}],
         "not": {"required": ["event"]}},
        {"title": "Event", "required": ["event"], "properties": {"event": {"type": "string"}},
         "not": {"anyOf": [{"required": ["text"]}, {"required": ["intent"]}]}},
    ]})
    text: str | None = Field(default=None, max_length=10_000)
    intent: str | None = Field(default=None, max_length=200)
    event: str | None = Field(
        default=None, min_length=1, max_length=200,
        description="A backend result such as STAR's query_success: sent to the policy as an "
        "input with this intent and no text (so the NLU never reads it), as `dmpl evaluate` "
        "sends a transcript's event turn.")

    @model_validator(mode="after")
    def _one_of(self) -> InputBody:
        if self.event is not None and (self.text is not None or self.intent is not None):
            raise ValueError("an event is sent alone: give 'event', or 'text'/'intent'")
        if self.text is None and self.intent is None and self.event is None:
            raise ValueError("an input needs 'text' or 'intent' (or both), or an 'event'")
        return self

    def as_input(self) -> tuple[str | None, str | None]:
        """(text, intent) as the interpreter takes them: an event is an intent without text."""
        return (None, self.event) if self.event is not None else (self.text, self.intent)


class AckBody(BaseModel):
    model_config = ConfigDict(extra="forbid")
    seq: Position


class SessionSummary(Out):
    id: str
    status: str = Field(description="idle, running, suspended or ended.")
    policy_id: int | None
    version: int | None
    draft: bool
    turns: int
    updated_at: str


class SessionStarted(Out):
    id: str
    status: str
    policy_id: int | None = Field(description="null for a draft.")
    version: int | None
    seed: int
    draft: bool
    document_hash: str | None = Field(description="A draft's document, by content hash.")
    events: list[LogEntry] = Field(description="The start turn's entries (its opening acts).")


class SessionDetail(Out):
    id: str
    status: str
    policy_id: int | None
    version: int | None
    draft: bool
    document_hash: str | None
    seed: int
    variables: dict[str, Any]
    path: list[Any]
    ack_mode: bool
    acked_seq: int
    last_act_seq: int
    pending_seqs: list[int]
    turns: int
    last_event: int
    sender: str | None
    created_at: str
    updated_at: str
    live: bool = Field(description="Loaded in this process.")


class RunnerUp(Out):
    intent: str
    confidence: float


class Understood(Out):
    """What the NLU made of the input's words (the studio's trace shows it)."""

    intent: str | None = Field(description="The intent taken; null when not sure enough.")
    confidence: float
    best: str | None = Field(default=None, description="The nearest intent, even below the "
                             "threshold.")
    runner_up: RunnerUp | None = None
    exact: bool = Field(default=False, description="The words are one of the examples.")
    threshold: float | None = None


class TurnAnswer(Out):
    status: str
    outcome: str = Field(description="done, or interrupted (a later input barged in).")
    input_id: int | None
    events: list[LogEntry]
    understood: Understood | None = Field(
        default=None, description="The NLU's reading of a text input; null otherwise.")


class EventsPage(Out):
    events: list[LogEntry]
    last_event: int
    status: str


class Acked(Out):
    acked_seq: int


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
            "events": result.events, "understood": result.understood}


async def submit_input(svc: Services, session_id: str, text: str | None,
                       intent: str | None) -> TurnResult:
    wait = svc.limiter.take(session_id)
    if wait is not None:
        raise ApiError(429, f"too many inputs for this session; retry in {wait:.2f}s",
                       code="rate_limited", headers={"Retry-After": str(max(1, round(wait)))})
    result: TurnResult = await _guard(svc, svc.runtime.submit(session_id, text, intent),
                                      session_id)
    return result


def _resolve(svc: Services, ref: str) -> tuple[int, bool]:
    with svc.db.read() as s:
        policy = policy_repo.find(s, ref)
        if policy is None:
            raise ApiError(404, f"no policy {ref!r}", code="not_found", pointer="/policy")
        return policy.id, policy.public


def check_live_cap(svc: Services, policy_id: int) -> None:
    """429 when the policy has as many live sessions in this process as it may and none of
    them is idle (an idle one is unloaded to make room)."""
    if not svc.live_cap.make_room(svc.runtime.actors, policy_id):
        raise too_many("live sessions of this policy",
                       min(60.0, svc.settings.idle_unload_seconds))


async def _fast_start(call: HotCall) -> Response | None:
    body = call.model(SessionCreate)
    if body is None or "document" in body.model_fields_set:  # (a draft: the declared route)
        return None
    svc = call.services
    return await _start(svc, body, svc.tokens.accepts(call.header(b"authorization")),
                        call.client())


@router.post("", status_code=201, response_model=SessionStarted,
             responses=errors(401, 404, 413, 422, 429))
@fast(_fast_start)
async def create_session(body: SessionCreate, svc: Svc, credentials: Bearer,
                         request: Request) -> Response:
    """Start a session. Without the token only on a ``public`` policy (the chat widget)."""
    return await _start(svc, body, has_token(svc, credentials), client_of(request))


async def _start(svc: Services, body: SessionCreate, token: bool, client: str) -> Response:
    draft = "document" in body.model_fields_set
    if draft and not token:
        raise unauthorized()
    policy_id = body.policy_id
    if body.policy is not None or not token:
        ref = body.policy if body.policy is not None else str(body.policy_id)
        try:
            policy_id, public = await svc.runtime.io(_resolve, svc, ref)
        except ApiError:
            if not token:
                raise unauthorized() from None
            raise
        if not public and not token:
            raise unauthorized()
    # Spent once the caller may start here, so that a refused caller spends nothing; only by
    # visitors of a public policy: the token's holder is the site's own backend (a chat
    # connector speaks for all its users from one address) and may write policies anyway.
    if not token:
        spend(svc, "session_starts", client)
    if draft:
        await svc.runtime.io(check_document, svc, body.document)
    elif policy_id is not None:
        check_live_cap(svc, policy_id)
    try:
        started = await svc.runtime.start(policy_id, body.version, body.seed,
                                          ack_mode=body.ack,
                                          draft=body.document if draft else None)
    except PolicyMissing as exc:
        raise ApiError(404, exc.what, code="not_found", pointer="/policy_id") from None
    except StateTooLarge as exc:
        raise ApiError(422, exc.entry["message"], code="state_too_large") from None
    svc.live_cap.started(started.row["id"], policy_id)
    return hot_json({**started.row, "events": started.events}, 201)


@router.get("", dependencies=_TOKEN, response_model=list[SessionSummary],
            responses=errors(401, 422))
async def list_sessions(
    svc: Svc, policy_id: Id | None = None, limit: Annotated[int, Query(ge=1, le=1000)] = 100
) -> list[dict[str, Any]]:
    return await svc.runtime.io(reads.list_sessions, svc.db, policy_id, limit)


async def _input(svc: Services, session_id: str, body: InputBody) -> Response:
    return hot_json(turn_response(await submit_input(svc, session_id, *body.as_input())))


async def _fast_input(call: HotCall) -> Response | None:
    session_id = call.path("session_id")
    body = call.model(InputBody)
    if body is None or not valid(SESSION_ID, session_id):
        return None
    svc = call.services
    await check_visitor(svc, session_id, svc.tokens.accepts(call.header(b"authorization")))
    return await _input(svc, session_id, body)


@router.post("/{session_id}/input", dependencies=_VISITOR, response_model=TurnAnswer,
             responses=errors(401, 404, 409, 413, 422, 429))
@fast(_fast_input)
async def post_input(session_id: SessionId, body: InputBody, svc: Svc) -> Response:
    return await _input(svc, session_id, body)


@router.get("/{session_id}", dependencies=_TOKEN, response_model=SessionDetail,
            responses=errors(401, 404, 422))
async def get_session(session_id: SessionId, svc: Svc) -> dict[str, Any]:
    out: dict[str, Any] = await _guard(
        svc, svc.runtime.io(reads.details, svc.db, svc.programs, session_id), session_id
    )
    out["live"] = session_id in svc.runtime.actors
    return out


@router.get("/{session_id}/events", dependencies=_VISITOR, response_model=EventsPage,
            responses=errors(401, 404, 422))
async def get_events(
    session_id: SessionId, svc: Svc, after: Position = 0,
    limit: Annotated[int, Query(ge=1, le=10_000)] = 1000,
) -> dict[str, Any]:
    out: dict[str, Any] = await _guard(
        svc, svc.runtime.io(reads.events_after, svc.db, session_id, after, limit), session_id
    )
    return out


@router.post("/{session_id}/ack", dependencies=_VISITOR, response_model=Acked,
             responses=errors(401, 404, 409, 413, 422))
async def ack(session_id: SessionId, body: AckBody, svc: Svc) -> dict[str, Any]:
    try:
        acked = await _guard(svc, svc.runtime.ack(session_id, body.seq), session_id)
    except ValueError as exc:
        raise ApiError(422, str(exc), code="invalid", pointer="/seq") from None
    return {"acked_seq": acked}


@router.delete("/{session_id}", status_code=204, dependencies=_VISITOR,
               responses=errors(401, 404, 422))
async def delete_session(session_id: SessionId, svc: Svc) -> Response:
    if not await svc.runtime.delete(session_id):
        raise not_found("session", session_id)
    return Response(status_code=204)


def _sse(entry: dict[str, Any]) -> str:
    return f"id: {entry['id']}\ndata: {json.dumps(entry, separators=(',', ':'))}\n\n"


@router.get("/{session_id}/stream", dependencies=_VISITOR, response_class=StreamingResponse,
            responses={**sse("Server-sent events: log entries (`id:` is the log id), then "
                             "`event: closed` when the session is deleted."),
                       **errors(401, 404, 422)})
async def stream(
    session_id: SessionId, request: Request, svc: Svc,
    after: Position | None = None,
    last_event_id: Annotated[str | None, Header()] = None,
) -> StreamingResponse:
    """Server-sent events: the log after ``after`` (or Last-Event-ID), then live entries,
    each exactly once and in log order (whichever process wrote them)."""
    start = after
    if start is None and last_event_id and last_event_id.isascii() and last_event_id.isdigit():
        # The browser sends back the last ``id:`` it saw; one out of range names no entry.
        if not in_range(last_event_id):
            raise ApiError(422, "Last-Event-ID is past the largest log position", code="invalid",
                           errors=[{"pointer": "/last-event-id", "in": "header",
                                    "message": "Last-Event-ID is past the largest log position",
                                    "code": "invalid"}])
        start = int(last_event_id)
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
