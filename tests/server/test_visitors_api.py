"""Visitors (the chat widget): a ``public`` policy's sessions run without the token."""

from __future__ import annotations

import httpx
import pytest
from srv_helpers import acts, make_policy
from srv_policies import ECHO

pytestmark = pytest.mark.anyio


def _visitor(client: httpx.AsyncClient) -> httpx.AsyncClient:
    """The same app, without the Authorization header."""
    return httpx.AsyncClient(transport=client._transport, base_url="http://test", timeout=30)


async def test_a_visitor_converses_with_a_public_policy_by_name(client: httpx.AsyncClient) -> None:
    await make_policy(client, ECHO, name="Echo", public=True)
    async with _visitor(client) as v:
        r = await v.post("/api/sessions", json={"policy": "Echo", "ack": True, "seed": 0})
        assert r.status_code == 201, r.text
        sid = r.json()["id"]
        assert acts(r.json()["events"]) == ["say something"]
        assert (await v.post(f"/api/sessions/{sid}/ack", json={"seq": 1})).status_code == 200
        turn = await v.post(f"/api/sessions/{sid}/input", json={"text": "hello"})
        assert turn.status_code == 200 and acts(turn.json()["events"])[0] == "you said: hello"
        log = (await v.get(f"/api/sessions/{sid}/events")).json()["events"]
        assert [e["type"] for e in log][:4] == ["start", "act", "turn", "ack"]
        # The authoring side of the same session stays behind the token.
        assert (await v.get(f"/api/sessions/{sid}")).status_code == 401
        assert (await v.get("/api/sessions")).status_code == 401
        assert (await v.get("/api/policies")).status_code == 401
        assert (await v.delete(f"/api/sessions/{sid}")).status_code == 204
    assert (await client.get(f"/api/sessions/{sid}")).status_code == 404


async def test_a_private_policy_or_a_draft_needs_the_token(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO, name="Private")
    own = (await client.post("/api/sessions", json={"policy_id": pid, "seed": 0})).json()["id"]
    async with _visitor(client) as v:
        for body in ({"policy": "Private"}, {"policy_id": pid}, {"policy": str(pid)},
                     {"policy": "No such policy"}, {"document": ECHO}):
            r = await v.post("/api/sessions", json=body)
            assert r.status_code == 401, (body, r.text)
            assert r.json()["errors"][0]["code"] == "unauthorized"
        for method, route, body in (("POST", "/input", {"text": "hi"}), ("GET", "/events", None),
                                    ("POST", "/ack", {"seq": 1}), ("DELETE", "", None),
                                    ("GET", "/stream", None)):
            for sid in (own, "unknown-session-id"):
                r = await v.request(method, f"/api/sessions/{sid}{route}", json=body)
                assert r.status_code == 401, (method, route, sid, r.text)
    # Made private again, a public policy's sessions close to visitors.
    pub = await make_policy(client, ECHO, name="Open", public=True)
    async with _visitor(client) as v:
        sid = (await v.post("/api/sessions", json={"policy": "Open"})).json()["id"]
        assert (await client.patch(f"/api/policies/{pub}", json={"public": False})).status_code == 200
        assert (await v.post(f"/api/sessions/{sid}/input", json={"text": "hi"})).status_code == 401


async def test_policy_by_reference_with_the_token(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO, name="Echo")
    r = await client.post("/api/sessions", json={"policy": "Echo", "seed": 0})
    assert r.status_code == 201 and r.json()["policy_id"] == pid
    missing = await client.post("/api/sessions", json={"policy": "Nope"})
    assert missing.status_code == 404 and missing.json()["errors"][0]["pointer"] == "/policy"
    both = await client.post("/api/sessions", json={"policy": "Echo", "policy_id": pid})
    assert both.status_code == 422
