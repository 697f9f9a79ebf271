"""History names its authors: a token's display name, else the name the studio sends."""

from __future__ import annotations

import httpx
import pytest
from conftest import Running
from srv_policies import ECHO, ENDER

from server.auth import named_tokens

pytestmark = pytest.mark.anyio

NAMED = "Ana Writer:tok-ana,\n Bo: tok-bo"


async def _authors(client: httpx.AsyncClient, pid: int) -> list[str]:
    versions = (await client.get(f"/api/policies/{pid}/versions")).json()
    return [v["author"] for v in versions]


async def test_a_named_token_signs_its_saves(running: Running) -> None:
    async with running(api_tokens=NAMED) as (_app, client):
        ana = {"Authorization": "Bearer tok-ana"}
        bo = {"Authorization": "Bearer tok-bo"}
        assert (await client.get("/api/whoami", headers=ana)).json() == {"name": "Ana Writer"}
        assert (await client.get("/api/whoami")).json() == {"name": None}  # the plain token
        r = await client.post("/api/policies", headers=ana,
                              json={"name": "echo", "document": ECHO, "author": "someone else"})
        assert r.status_code == 201, r.text
        pid = r.json()["id"]
        r = await client.put(f"/api/policies/{pid}", headers=bo, json={"document": ENDER})
        assert r.status_code == 200, r.text
        # The token's name wins over a claimed one; the history lists both writers.
        assert await _authors(client, pid) == ["Ana Writer", "Bo"]
        assert (await client.get("/api/whoami",
                                 headers={"Authorization": "Bearer tok-nobody"})).status_code == 401


async def test_a_plain_token_saves_under_the_name_sent(running: Running) -> None:
    async with running() as (_app, client):
        r = await client.post("/api/policies",
                              json={"name": "echo", "document": ECHO, "author": "  Cleo  "})
        pid = r.json()["id"]
        await client.put(f"/api/policies/{pid}", json={"document": ENDER})
        assert await _authors(client, pid) == ["Cleo", "api"]
        r = await client.put(f"/api/policies/{pid}", json={"document": ECHO, "author": "x" * 201})
        assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/author"


def test_named_tokens_setting_is_read_and_checked() -> None:
    assert named_tokens("a:b:t1, c:t2\n\n") == {"t1": "a:b", "t2": "c"}
    assert named_tokens(None) == {}
    with pytest.raises(ValueError, match="entry 2 must be 'name:token'"):
        named_tokens("a:t1,no-colon")
    with pytest.raises(ValueError, match="entry 1"):
        named_tokens(":t1")
