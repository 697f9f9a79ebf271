"""The Rasa-compatible REST channel."""

from __future__ import annotations

from typing import Any

import httpx
import pytest
from srv_helpers import make_policy
from srv_policies import ECHO, ENDER

pytestmark = pytest.mark.anyio
HOOK = "/webhooks/rest/webhook"
NO_AUTH = {"Authorization": ""}


async def test_new_sender_starts_a_session(client: httpx.AsyncClient) -> None:
    await make_policy(client, ECHO)
    r = await client.post(HOOK, params={"policy": "echo"}, json={"sender": "u1", "message": "hi"})
    assert r.status_code == 200
    assert r.json() == [
        {"recipient_id": "u1", "text": "say something"},
        {"recipient_id": "u1", "text": "you said: hi"},
        {"recipient_id": "u1", "text": "say something"},
    ]
    r = await client.post(HOOK, params={"policy": "echo"}, json={"sender": "u1", "message": "yo"})
    assert [m["text"] for m in r.json()] == ["you said: yo", "say something"]
    sessions = (await client.get("/api/sessions")).json()
    assert len(sessions) == 1


async def test_private_policy_needs_token_public_does_not(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    msg = {"sender": "w", "message": "hey"}
    r = await client.post(HOOK, params={"policy": pid}, json=msg, headers=NO_AUTH)
    assert r.status_code == 401
    await client.patch(f"/api/policies/{pid}", json={"public": True})
    r = await client.post(HOOK, params={"policy": pid}, json=msg, headers=NO_AUTH)
    assert r.status_code == 200 and r.json()[-1]["text"] == "say something"
    # The chat channel opens nothing else.
    assert (await client.get("/api/sessions", headers=NO_AUTH)).status_code == 401


async def test_intent_messages_custom_payloads_and_restart(client: httpx.AsyncClient) -> None:
    doc: dict[str, Any] = {**ENDER, "main": {"@do": [
        {"@act": {"`card`": "`welcome`"}}, *ENDER["main"]["@do"]]}}
    await make_policy(client, doc, name="cards")
    first = await client.post(HOOK, params={"policy": "cards"},
                              json={"sender": "s", "message": "/bye"})
    assert first.json() == [{"recipient_id": "s", "custom": {"card": "welcome"}},
                            {"recipient_id": "s", "text": "hi"}]
    # The session ended; the same sender starts over.
    again = await client.post(HOOK, params={"policy": "cards"},
                              json={"sender": "s", "message": "hello"})
    assert [m.get("text") for m in again.json()] == [None, "hi", "again", None, "hi"]
    assert len((await client.get("/api/sessions")).json()) == 2


async def test_channel_errors_are_explicit(client: httpx.AsyncClient) -> None:
    r = await client.post(HOOK, json={"sender": "x", "message": "hi"})
    assert r.status_code == 422 and "policy" in r.json()["errors"][0]["message"]
    r = await client.post(HOOK, params={"policy": "nope"}, json={"sender": "x", "message": "hi"})
    assert r.status_code == 404
    r = await client.post(HOOK, params={"policy": "nope"}, json={"message": "hi"})
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/sender"


async def test_default_policy(running: Any) -> None:
    async with running(default_policy="echo") as (_app, c):
        await make_policy(c, ECHO)
        r = await c.post(HOOK, json={"sender": "d", "message": "x"})
        assert r.status_code == 200 and r.json()[1]["text"] == "you said: x"
