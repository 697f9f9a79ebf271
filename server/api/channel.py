"""A Rasa-compatible REST channel, so existing chat widgets can talk to a policy."""

from __future__ import annotations

import asyncio
import weakref
from typing import Annotated, Any

from fastapi import APIRouter, Header, Query, Request, Response
from pydantic import BaseModel, ConfigDict, Field

from server.api._ids import POLICY_REF, PolicyRef
from server.api._route import ApiRoute
from server.api._schemas import Out, errors, hot_json
from server.api.hot_routes import HotCall, fast, valid
from server.api.sessions import check_live_cap, submit_input, turn_response
from server.deps import Services, Svc, client_of, spend, unauthorized
from server.errors import ApiError
from server.runtime._turn import TurnResult

router = APIRouter(tags=["channel"], route_class=ApiRoute)


class RestMessage(BaseModel):
    model_config = ConfigDict(extra="ignore")
    sender: str = Field(min_length=1, max_length=200)
    message: str = Field(max_length=10_000)
    metadata: dict[str, Any] | None = None


class RestReply(Out):
    """A Rasa REST channel message: an act whose payload is a string is ``text``, any other
    payload (or a runtime error, ``{"type": "error", …}``) is ``custom``."""

    recipient_id: str
    text: str | None = None
    custom: Any = None


_locks: weakref.WeakValueDictionary[tuple[int, str], asyncio.Lock] = (
    weakref.WeakValueDictionary()
)


async def _policy(svc: Services, ref: str | None, authorized: bool) -> int:
    """The policy's id. Without a valid token only a public policy answers: a private one and
    one that does not exist are the same 401, so the channel does not tell them apart."""
    ref = ref or svc.settings.default_policy
    if not ref:
        raise ApiError(422, "name the policy with ?policy=ID_OR_NAME (no default is configured)",
                       code="invalid", pointer="?policy")
    refs = svc.runtime.refs
    found = refs.policy(ref)
    if found is None:
        generation = refs.generation
        found = await svc.runtime.read(svc.db.hot.policy_ref, ref)
        if found is not None:
            refs.keep_policy(ref, found, generation)
    if found is None or not (authorized or found[1]):
        if not authorized:
            raise unauthorized()
        raise ApiError(404, f"no policy {ref!r}", code="not_found", pointer="?policy")
    return found[0]


async def _sender_session(svc: Services, policy_id: int, sender: str) -> str | None:
    """The sender's live session in the database; an ended one is released so that a
    new one can start."""
    found = await svc.runtime.read(svc.db.hot.sender_session, policy_id, sender)
    if found is None:
        return None
    sid, status = found
    if status == "ended":
        await svc.runtime.io(_release, svc, sid)
        return None
    return sid


def _release(svc: Services, session_id: str) -> None:
    with svc.db.write_conn() as c, c.begin():
        svc.db.hot.release_sender(c, session_id)


async def _cached_turn(svc: Services, session_id: str, text: str | None,
                       intent: str | None) -> TurnResult | None:
    """The turn on the session the sender was last seen with; ``None`` when that session
    has ended or is gone meanwhile (nothing was stored: the sender is looked up again)."""
    try:
        return await submit_input(svc, session_id, text, intent)
    except ApiError as exc:
        if exc.status == 404 or exc.errors[0].get("code") == "session_ended":
            return None
        raise


def to_messages(sender: str, events: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for e in events:
        if e["type"] == "act":
            payload = e["payload"]
            key = "text" if isinstance(payload, str) else "custom"
            out.append({"recipient_id": sender, key: payload})
        elif e["type"] == "error":
            err = {k: e.get(k) for k in ("type", "code", "pointer", "message")}
            out.append({"recipient_id": sender, "custom": err})
    return out


async def _fast_webhook(call: HotCall) -> Response | None:
    policy = call.query("policy")
    body = call.model(RestMessage)
    if body is None or (policy is not None and not valid(POLICY_REF, policy)):
        return None
    return await _message(call.services, body, policy, call.header(b"authorization"),
                          call.client())


@router.post("/webhooks/rest/webhook", response_model=list[RestReply],
             responses=errors(401, 404, 409, 413, 422, 429))
@fast(_fast_webhook)
async def rest_webhook(
    body: RestMessage,
    svc: Svc,
    request: Request,
    policy: Annotated[PolicyRef | None, Query()] = None,
    authorization: Annotated[str | None, Header()] = None,
) -> Response:
    """One message from ``sender``; answers with the acts as Rasa messages.

    A message ``/name`` is the intent ``name``. A new sender (or one whose session
    ended) starts a session; its opening acts come first in the answer.
    """
    return await _message(svc, body, policy, authorization, client_of(request))


async def _message(svc: Services, body: RestMessage, policy: str | None,
                   authorization: str | None, client: str) -> Response:
    # The token first (no database), so that nothing is looked up for an unknown caller
    # beyond the policy's public flag.
    authorized = svc.tokens.accepts(authorization)
    policy_id = await _policy(svc, policy, authorized)
    text: str | None = body.message
    intent = None
    if body.message.startswith("/") and len(body.message) > 1 and " " not in body.message:
        text, intent = None, body.message[1:]
    refs = svc.runtime.refs
    events: list[dict[str, Any]] = []
    result = None
    sid = refs.session(policy_id, body.sender)
    if sid is not None:
        result = await _cached_turn(svc, sid, text, intent)
        if result is None:
            refs.forget_session(policy_id, body.sender)
    if result is None:
        key = (policy_id, body.sender)
        lock = _locks.get(key)
        if lock is None:
            lock = _locks[key] = asyncio.Lock()
        async with lock:
            sid = await _sender_session(svc, policy_id, body.sender)
            if sid is None:
                # Only a new sender's first message starts a session: the limits are spent
                # here, never on a turn; only by visitors (as ``sessions._start`` does).
                if not authorized:
                    spend(svc, "session_starts", client)
                check_live_cap(svc, policy_id)
                started = await svc.runtime.start(policy_id, None, None, sender=body.sender)
                sid = started.row["id"]
                svc.live_cap.started(sid, policy_id)
                events.extend(started.events)
            refs.keep_session(policy_id, body.sender, sid)
        result = await submit_input(svc, sid, text, intent)
    if result.status == "ended":
        refs.forget_session(policy_id, body.sender)
    events.extend(turn_response(result)["events"])
    return hot_json(to_messages(body.sender, events))
