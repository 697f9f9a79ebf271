"""The chat turn routes read their own parameters (``server.api.hot_routes``): every answer is
the one the declared FastAPI endpoint gives, whichever reading ran."""

from __future__ import annotations

import json
from collections.abc import Awaitable, Callable
from typing import Any

import httpx
import pytest
from conftest import Running
from srv_helpers import make_policy
from srv_policies import ECHO

from server.api import hot_routes

pytestmark = pytest.mark.anyio
HOOK = "/webhooks/rest/webhook"
NO_AUTH = {"Authorization": ""}

Exchange = Callable[[httpx.AsyncClient, int, str, str], Awaitable[httpx.Response]]
"""A request, given the client, the policy's id and name, and a new session of it."""


def _hook(params: dict[str, Any] | None, body: Any, headers: dict[str, str] | None = None,
          raw: bytes | None = None) -> Exchange:
    async def send(client: httpx.AsyncClient, pid: int, name: str, _sid: str) -> httpx.Response:
        query = {"policy": str(pid)} if params is None else {
            k: v.format(name=name) for k, v in params.items()}
        if raw is not None:
            return await client.post(HOOK, params=query, content=raw,
                                     headers={"Content-Type": "application/json"})
        return await client.post(HOOK, params=query, json=body, headers=headers)
    return send


def _input(body: Any, sid: str | None = None, headers: dict[str, str] | None = None,
           content_type: str | None = None) -> Exchange:
    async def send(client: httpx.AsyncClient, _pid: int, _name: str,
                   own: str) -> httpx.Response:
        url = f"/api/sessions/{sid if sid is not None else own}/input"
        if content_type is not None:
            return await client.post(url, content=json.dumps(body).encode(),
                                     headers={"Content-Type": content_type, **(headers or {})})
        return await client.post(url, json=body, headers=headers)
    return send


def _start(body: Any, headers: dict[str, str] | None = None) -> Exchange:
    async def send(client: httpx.AsyncClient, pid: int, name: str, _sid: str) -> httpx.Response:
        filled = {k: pid if v == "{pid}" else name if v == "{name}" else v
                  for k, v in body.items()}
        return await client.post("/api/sessions", json=filled, headers=headers)
    return send


CASES: dict[str, Exchange] = {
    "start: by id": _start({"policy_id": "{pid}", "seed": 3}),
    "start: by name": _start({"policy": "{name}"}),
    "start: a visitor of a private policy": _start({"policy_id": "{pid}"}, NO_AUTH),
    "start: no such policy": _start({"policy_id": 999_999}),
    "start: both sources": _start({"policy_id": "{pid}", "policy": "{name}"}),
    "start: an id out of range": _start({"policy_id": 2**40}),
    "start: a draft": _start({"document": ECHO}),
    "start: a visitor's draft": _start({"document": ECHO}, NO_AUTH),
    "hook: a message": _hook(None, {"sender": "a", "message": "hello"}),
    "hook: an intent": _hook(None, {"sender": "b", "message": "/greet"}),
    "hook: by name": _hook({"policy": "{name}"}, {"sender": "c", "message": "hi"}),
    "hook: a visitor of a private policy": _hook(None, {"sender": "d", "message": "hi"},
                                                 NO_AUTH),
    "hook: no such policy": _hook({"policy": "nope"}, {"sender": "e", "message": "hi"}),
    "hook: a NUL in the policy": _hook({"policy": "a\x00b"}, {"sender": "f", "message": "hi"}),
    "hook: an empty policy": _hook({"policy": ""}, {"sender": "g", "message": "hi"}),
    "hook: no sender": _hook(None, {"message": "hi"}),
    "hook: a message too long": _hook(None, {"sender": "h", "message": "x" * 10_001}),
    "hook: malformed JSON": _hook(None, None, raw=b'{"sender": "i", "message": '),
    "hook: a lone surrogate": _hook(None, None, raw=b'{"sender": "j", "message": "\\ud800"}'),
    "input: text": _input({"text": "hello"}),
    "input: an event": _input({"event": "query_success"}),
    "input: text and event": _input({"text": "x", "event": "y"}),
    "input: an unknown field": _input({"text": "x", "mood": "happy"}),
    "input: nothing": _input({}),
    "input: a visitor of a private policy": _input({"text": "x"}, headers=NO_AUTH),
    "input: an unknown session": _input({"text": "x"}, sid="nosuchsession"),
    "input: a session id with a dot": _input({"text": "x"}, sid="a.b"),
    "input: text/plain": _input({"text": "x"}, content_type="text/plain"),
    "input: a charset": _input({"text": "x"}, content_type="application/json; charset=utf-8"),
}


def _shape(r: httpx.Response) -> tuple[int, Any]:
    body = r.json()
    if r.status_code in (200, 201) and isinstance(body, dict):  # its acts, not its ids
        body = [e["payload"] for e in body["events"] if e["type"] == "act"]
    elif r.status_code == 200:
        body = [(m.get("text"), m.get("custom")) for m in body]
    return r.status_code, body


async def _answers(running: Running, policy: str) -> dict[str, tuple[int, Any]]:
    out = {}
    async with running() as (_app, client):
        pid = await make_policy(client, ECHO, name=policy)
        for name, send in CASES.items():
            sid = (await client.post("/api/sessions", json={"policy_id": pid})).json()["id"]
            out[name] = _shape(await send(client, pid, policy, sid))
    return out


async def test_both_readings_answer_alike(running: Running,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    read = hot_routes.HotCall.model
    taken: list[str] = []

    def counted(self: hot_routes.HotCall, cls: Any) -> Any:
        model = read(self, cls)
        if model is not None:
            taken.append(self.scope["path"])
        return model

    monkeypatch.setattr(hot_routes.HotCall, "model", counted)
    fast = await _answers(running, "echo-fast")
    fast_reads = len(taken)
    monkeypatch.setattr(hot_routes.HotCall, "model", lambda _self, _cls: None)
    declared = await _answers(running, "echo-declared")
    assert fast == declared
    # The good requests went through the fast reading; every refusal has its status.
    assert fast_reads >= 10
    assert fast["hook: a message"] == (200, [("say something", None), ("you said: hello", None),
                                           ("say something", None)])
    assert fast["input: text"][0] == 200 and fast["input: an event"][0] == 200
    statuses = {name: status for name, (status, _) in fast.items()}
    assert statuses["start: by id"] == statuses["start: by name"] == 201
    assert statuses["start: a draft"] == 201 and statuses["start: a visitor's draft"] == 401
    assert statuses["start: a visitor of a private policy"] == 401
    assert statuses["start: no such policy"] == 404
    assert statuses["hook: a visitor of a private policy"] == 401
    assert statuses["hook: no such policy"] == 404
    assert statuses["input: an unknown session"] == 404
    assert statuses["input: a visitor of a private policy"] == 401
    for name in ("hook: a NUL in the policy", "hook: an empty policy", "hook: no sender",
                 "hook: a message too long", "hook: malformed JSON", "hook: a lone surrogate",
                 "input: text and event", "input: an unknown field", "input: nothing",
                 "input: a session id with a dot", "start: both sources",
                 "start: an id out of range"):
        assert statuses[name] == 422, (name, fast[name])
