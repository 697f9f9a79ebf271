"""The chat channel's in-memory answers (``server.runtime.refs``) never outlive the truth.

A policy's ref and ``public`` flag are kept per process; writing a policy drops them (here, and
on PostgreSQL in the other processes). A sender's session is a hint: a session that ended or
was deleted meanwhile, by any path, sends the sender to a new one as before.
"""

from __future__ import annotations

import asyncio
from pathlib import Path

import httpx
import pytest
from srv_helpers import AUTH, make_policy
from srv_policies import ECHO, ENDER
from srv_process import ServerProcess

pytestmark = pytest.mark.anyio
HOOK = "/webhooks/rest/webhook"
NO_AUTH = {"Authorization": ""}


async def say(c: httpx.AsyncClient, policy: object, sender: str, text: str,
              headers: dict[str, str] | None = None) -> httpx.Response:
    return await c.post(HOOK, params={"policy": policy}, json={"sender": sender, "message": text},
                        headers=headers)


async def test_a_renamed_policy_is_found_by_its_new_name_only(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    assert (await say(client, "echo", "u", "a")).status_code == 200  # "echo" is kept now
    assert (await client.patch(f"/api/policies/{pid}", json={"name": "parrot"})).status_code == 200
    gone = await say(client, "echo", "u", "b")
    assert gone.status_code == 404 and gone.json()["errors"][0]["pointer"] == "?policy"
    again = await say(client, "parrot", "u", "c")  # same policy, same sender: same session
    assert [m["text"] for m in again.json()] == ["you said: c", "say something"]
    assert len((await client.get("/api/sessions")).json()) == 1
    # The old name can be given to another policy, and then means that one.
    await make_policy(client, {**ENDER, "name": "echo"}, name="echo")
    other = await say(client, "echo", "u", "d")
    assert [m.get("text") for m in other.json()][:1] == ["hi"]


async def test_public_is_read_again_after_every_policy_write(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO, public=True)
    assert (await say(client, pid, "w", "x", NO_AUTH)).status_code == 200
    assert (await client.patch(f"/api/policies/{pid}", json={"public": False})).status_code == 200
    assert (await say(client, pid, "w", "y", NO_AUTH)).status_code == 401
    assert (await say(client, "echo", "w", "y", NO_AUTH)).status_code == 401
    r = await client.put(f"/api/policies/{pid}", json={"document": ECHO, "public": True})
    assert r.status_code == 200
    assert (await say(client, pid, "w", "z", NO_AUTH)).status_code == 200


async def test_a_deleted_or_ended_session_sends_the_sender_to_a_new_one(
        client: httpx.AsyncClient) -> None:
    await make_policy(client, ENDER, name="cards")
    first = await say(client, "cards", "s", "hello")
    assert [m.get("text") for m in first.json()] == ["hi", "again", "hi"]
    [row] = (await client.get("/api/sessions")).json()
    # Deleted behind the channel's back: the next message starts over.
    assert (await client.delete(f"/api/sessions/{row['id']}")).status_code == 204
    second = await say(client, "cards", "s", "hello")
    assert [m.get("text") for m in second.json()] == ["hi", "again", "hi"]
    [row] = (await client.get("/api/sessions")).json()
    # Ended through the session API, not the channel: the next message starts over too.
    r = await client.post(f"/api/sessions/{row['id']}/input", json={"text": "bye"})
    assert r.json()["status"] == "ended"
    third = await say(client, "cards", "s", "hello")
    assert [m.get("text") for m in third.json()] == ["hi", "again", "hi"]
    sessions = (await client.get("/api/sessions")).json()
    assert len(sessions) == 2 and sum(s["status"] == "ended" for s in sessions) == 1


@pytest.mark.parametrize("db_url", ["postgresql"], indirect=True)
async def test_another_process_making_a_policy_private_is_heard(db_url: str,
                                                                 tmp_path: Path) -> None:
    a = ServerProcess(db_url, tmp_path / "a.log").start()
    b = ServerProcess(db_url, tmp_path / "b.log").start()
    try:
        async with httpx.AsyncClient(base_url=a.url, headers=AUTH, timeout=60) as ca, \
                httpx.AsyncClient(base_url=b.url, headers=AUTH, timeout=60) as cb:
            pid = await make_policy(ca, ECHO, public=True)
            for ref in ("echo", pid):  # both refs kept in A now
                assert (await say(ca, ref, "v", "x", NO_AUTH)).status_code == 200
            patched = await cb.patch(f"/api/policies/{pid}",
                                     json={"public": False, "name": "hidden"})
            assert patched.status_code == 200
            # A hears B's NOTIFY dmpl_policy at B's commit (a hint delivered asynchronously).
            async with asyncio.timeout(30):
                while (await say(ca, pid, "v", "y", NO_AUTH)).status_code != 401:
                    await asyncio.sleep(0.02)
            assert (await say(ca, "echo", "v", "z")).status_code == 404
            ok = await say(ca, "hidden", "v", "z")
            assert ok.status_code == 200 and ok.json()[0]["text"] == "you said: z"
    finally:
        a.stop()
        b.stop()
    for proc in (a, b):
        assert "Traceback" not in proc.log.read_text()
