"""A Rasa-compatible REST channel, so existing chat widgets can talk to a policy."""

from __future__ import annotations

import asyncio
import weakref
from typing import Annotated, Any

from fastapi import APIRouter, Header, Query, Request, Response
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy import select, update

from server.api._route import ApiRoute
from server.api._schemas import Out, errors, hot_json
from server.api.sessions import check_live_cap, submit_input, turn_response
from server.db import policies as repo
from server.db.models import SessionRow
from server.deps import Services, Svc, client_of, spend, unauthorized
from server.errors import ApiError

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


def _policy(svc: Services, ref: str | None, authorized: bool) -> int:
    """The policy's id. Without a valid token only a public policy answers: a private one and
    one that does not exist are the same 401, so the channel does not tell them apart."""
    ref = ref or svc.settings.default_policy
    if not ref:
        raise ApiError(422, "name the policy with ?policy=ID_OR_NAME (no default is configured)",
                       code="invalid", pointer="?policy")
    with svc.db.read() as s:
        policy = repo.find(s, ref)
        if policy is None or not (authorized or policy.public):
            if not authorized:
                raise unauthorized()
            raise ApiError(404, f"no policy {ref!r}", code="not_found", pointer="?policy")
        return policy.id


def _sender_session(svc: Services, policy_id: int, sender: str) -> str | None:
    """The sender's live session; an ended one is released so that a new one can start."""
    with svc.db.write() as s, s.begin():
        row = s.scalars(
            select(SessionRow).where(SessionRow.policy_id == policy_id,
                                     SessionRow.sender == sender)
        ).first()
        if row is None:
            return None
        if row.status == "ended":
            s.execute(update(SessionRow).where(SessionRow.id == row.id).values(sender=None))
            return None
        return row.id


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


@router.post("/webhooks/rest/webhook", response_model=list[RestReply],
             responses=errors(401, 404, 409, 413, 422, 429))
async def rest_webhook(
    body: RestMessage,
    svc: Svc,
    request: Request,
    policy: Annotated[str | None, Query(min_length=1, max_length=200,
                                        pattern=r"^[^\x00]*$")] = None,
    authorization: Annotated[str | None, Header()] = None,
) -> Response:
    """One message from ``sender``; answers with the acts as Rasa messages.

    A message ``/name`` is the intent ``name``. A new sender (or one whose session
    ended) starts a session; its opening acts come first in the answer.
    """
    # The token first (no database), so that nothing is looked up for an unknown caller
    # beyond the policy's public flag.
    authorized = svc.tokens.accepts(authorization)
    policy_id = await svc.runtime.io(_policy, svc, policy, authorized)
    key = (policy_id, body.sender)
    lock = _locks.get(key)
    if lock is None:
        lock = _locks[key] = asyncio.Lock()
    events: list[dict[str, Any]] = []
    async with lock:
        sid = await svc.runtime.io(_sender_session, svc, policy_id, body.sender)
        if sid is None:
            # Only a new sender's first message starts a session: the limits are spent here,
            # never on a turn.
            spend(svc, "session_starts", client_of(request))
            check_live_cap(svc, policy_id)
            started = await svc.runtime.start(policy_id, None, None, sender=body.sender)
            sid = started.row["id"]
            svc.live_cap.started(sid, policy_id)
            events.extend(started.events)
    text: str | None = body.message
    intent = None
    if body.message.startswith("/") and len(body.message) > 1 and " " not in body.message:
        text, intent = None, body.message[1:]
    result = await submit_input(svc, sid, text, intent)
    events.extend(turn_response(result)["events"])
    return hot_json(to_messages(body.sender, events))
