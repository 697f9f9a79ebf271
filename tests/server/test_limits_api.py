"""Floods (issue 12 item 10): error lists are cut to a count, each client has a budget of
session starts, uploads, policy writes and synthesis jobs, and a policy has a cap on live
sessions; a refusal is 429 with ``Retry-After`` and the error shape, and stores nothing."""

from __future__ import annotations

import asyncio
from typing import Any

import httpx
import pytest
from conftest import Running
from srv_helpers import make_policy
from srv_policies import ECHO, slow

pytestmark = pytest.mark.anyio
HOOK = "/webhooks/rest/webhook"
NO_AUTH = {"Authorization": ""}
TRANSCRIPT = {"id": "a", "turns": [{"speaker": "system", "intent": "hi", "text": "hi"}]}


def _refused(r: httpx.Response) -> None:
    assert r.status_code == 429, (r.status_code, r.text)
    assert int(r.headers["Retry-After"]) >= 1
    assert r.json()["errors"][0]["code"] == "rate_limited"


async def test_an_upload_of_150000_bad_rows_lists_the_first_errors_and_counts_them(
        client: httpx.AsyncClient) -> None:
    tsv = "agent\tintent\tutterance\n" + "x\n" * 150_000
    r = await client.post("/api/transcripts", files={"files": ("bad.tsv", tsv.encode())})
    assert r.status_code == 422
    body = r.json()
    assert len(body["errors"]) == 100 and body["error_count"] == 150_000
    assert body["errors"][0]["line"] == 2 and body["errors"][99]["line"] == 101
    assert len(r.content) < 50_000, len(r.content)
    assert (await client.get("/api/transcripts")).json() == []


async def test_the_cap_is_a_setting_and_short_lists_have_no_count(running: Running) -> None:
    bad = {"dmpl": "1.0", "main": {"@do": [{"@akt": i} for i in range(30)]}}
    async with running(max_errors=5) as (_app, client):
        r = await client.post("/api/validate", json={"document": bad})
        assert r.status_code == 200
        report = r.json()
        assert not report["valid"] and len(report["errors"]) == 5
        assert report["error_count"] >= 30
        r = await client.post("/api/policies", json={"name": "b", "document": bad})
        assert r.status_code == 422 and len(r.json()["errors"]) == 5
        assert r.json()["error_count"] == report["error_count"]
        r = await client.post("/api/policies", json={"name": "b", "document": {
            "dmpl": "1.0", "main": {"@akt": 1}}})
        assert r.status_code == 422 and "error_count" not in r.json()


async def test_visitors_session_starts_are_limited_per_client_and_turns_are_not(
        running: Running) -> None:
    async with running(session_starts_per_minute=6, session_starts_burst=3) as (_app, client):
        pid = await make_policy(client, ECHO, public=True)
        for _ in range(2):
            r = await client.post("/api/sessions", json={"policy_id": pid}, headers=NO_AUTH)
            assert r.status_code == 201
        r = await client.post(HOOK, params={"policy": pid}, json={"sender": "a", "message": "hi"},
                              headers=NO_AUTH)
        assert r.status_code == 200
        _refused(await client.post("/api/sessions", json={"policy_id": pid}, headers=NO_AUTH))
        _refused(await client.post(HOOK, params={"policy": pid},
                                   json={"sender": "b", "message": "hi"}, headers=NO_AUTH))
        # The channel's turns of a sender who has a session spend nothing.
        for i in range(10):
            r = await client.post(HOOK, params={"policy": pid},
                                  json={"sender": "a", "message": f"m{i}"}, headers=NO_AUTH)
            assert r.status_code == 200, r.text
        # The token's holder (the site's own backend: a chat connector speaks for every user
        # from one address) is not limited; without it a private policy is refused before
        # anything is spent.
        for i in range(5):
            r = await client.post(HOOK, params={"policy": pid},
                                  json={"sender": f"backend-{i}", "message": "hi"})
            assert r.status_code == 200, r.text
            assert (await client.post("/api/sessions", json={"policy_id": pid})).status_code == 201
        private = await make_policy(client, ECHO, name="private")
        r = await client.post("/api/sessions", json={"policy_id": private}, headers=NO_AUTH)
        assert r.status_code == 401
        assert len((await client.get("/api/sessions")).json()) == 13


async def test_uploads_policy_writes_and_jobs_are_limited(running: Running) -> None:
    limits = {"uploads_per_minute": 1, "uploads_burst": 2, "policy_writes_per_minute": 1,
              "policy_writes_burst": 3, "jobs_per_minute": 1, "jobs_burst": 1}
    async with running(**limits) as (_app, client):
        pid = await make_policy(client, ECHO)
        assert (await client.patch(f"/api/policies/{pid}", json={"public": True})).status_code \
            == 200
        r = await client.put(f"/api/policies/{pid}", json={"document": ECHO})
        assert r.status_code == 200
        _refused(await client.post("/api/policies", json={"name": "x", "document": ECHO}))
        _refused(await client.put(f"/api/policies/{pid}", json={"document": ECHO}))
        # Reads are not writes.
        assert (await client.get(f"/api/policies/{pid}")).status_code == 200
        sets = []
        for i in range(2):
            r = await client.post("/api/transcripts",
                                  json={"name": f"t{i}", "transcripts": [TRANSCRIPT]})
            assert r.status_code == 201, r.text
            sets.append(r.json()["id"])
        _refused(await client.post("/api/transcripts",
                                   json={"name": "t2", "transcripts": [TRANSCRIPT]}))
        assert len((await client.get("/api/transcripts")).json()) == 2
        body: dict[str, Any] = {"transcript_set_id": sets[0], "options": {"iterations": 1}}
        r = await client.post("/api/synthesis", json=body)
        assert r.status_code == 202, r.text
        _refused(await client.post("/api/synthesis", json=body))
        assert len((await client.get("/api/synthesis")).json()) == 1
        assert [p["name"] for p in (await client.get("/api/policies")).json()][:1] == ["echo"]


async def test_at_the_cap_the_oldest_idle_session_leaves_memory(running: Running) -> None:
    async with running(max_live_sessions_per_policy=2) as (app, client):
        actors = app.state.services.runtime.actors
        pid = await make_policy(client, ECHO, public=True)
        other = await make_policy(client, ECHO, name="other")
        first = (await client.post("/api/sessions", json={"policy_id": pid})).json()["id"]
        r = await client.post(HOOK, params={"policy": pid}, json={"sender": "a", "message": "hi"})
        assert r.status_code == 200
        assert first in actors
        # A third start unloads the oldest idle session of the policy (not another policy's).
        r = await client.post(HOOK, params={"policy": pid}, json={"sender": "b", "message": "hi"},
                              headers=NO_AUTH)
        assert r.status_code == 200, r.text
        assert first not in actors and len(actors) == 2
        assert (await client.post("/api/sessions", json={"policy_id": other})).status_code == 201
        # The unloaded session lost nothing: its next input loads it again.
        r = await client.post(f"/api/sessions/{first}/input", json={"text": "still here"})
        assert r.status_code == 200
        assert [e["payload"] for e in r.json()["events"] if e["type"] == "act"] == [
            "you said: still here", "say something"]
        assert first in actors


async def test_a_session_that_left_memory_on_its_own_frees_its_place(
        running: Running) -> None:
    async with running(max_live_sessions_per_policy=2) as (app, client):
        actors = app.state.services.runtime.actors
        pid = await make_policy(client, ECHO, public=True)
        other = await make_policy(client, ECHO, name="other")
        a, b = [(await client.post("/api/sessions", json={"policy_id": pid})).json()["id"]
                for _ in range(2)]
        assert (await client.post("/api/sessions", json={"policy_id": other})).status_code == 201
        assert actors[a].unload()  # as its idle time does
        # The policy has one live session now: a start makes no room at ``b``'s cost.
        assert (await client.post("/api/sessions", json={"policy_id": pid})).status_code == 201
        assert b in actors and len(actors) == 3


async def test_a_start_is_refused_while_every_live_session_is_mid_turn(
        running: Running) -> None:
    async with running(max_live_sessions_per_policy=1) as (app, client):
        actors = app.state.services.runtime.actors
        pid = await make_policy(client, slow(steps=40), public=True)
        busy = (await client.post("/api/sessions", json={"policy_id": pid})).json()["id"]
        turn = asyncio.create_task(
            client.post(f"/api/sessions/{busy}/input", json={"text": "go"}))
        for _ in range(200):
            if actors[busy].busy:
                break
            await asyncio.sleep(0.01)
        assert actors[busy].busy
        _refused(await client.post("/api/sessions", json={"policy_id": pid}))
        assert len((await client.get("/api/sessions")).json()) == 1
        assert (await turn).status_code == 200
        # Idle again: the next start unloads it.
        assert (await client.post("/api/sessions", json={"policy_id": pid})).status_code == 201
        assert busy not in actors
