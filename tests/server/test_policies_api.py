"""Authoring API: policies, versions, validation, and their bad inputs."""

from __future__ import annotations

import httpx
import pytest
from srv_helpers import make_policy
from srv_policies import ECHO, ENDER

pytestmark = pytest.mark.anyio


async def test_create_get_and_list(client: httpx.AsyncClient) -> None:
    r = await client.post("/api/policies", json={"name": "echo", "document": ECHO})
    assert r.status_code == 201
    body = r.json()
    assert (body["name"], body["version"]) == ("echo", 1)
    got = (await client.get(f"/api/policies/{body['id']}")).json()
    assert got["document"] == ECHO and got["version"] == 1
    listed = (await client.get("/api/policies")).json()
    assert [p["name"] for p in listed] == ["echo"]


async def test_versions_are_immutable_and_numbered(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    r = await client.put(f"/api/policies/{pid}", json={"document": ENDER, "message": "v2"})
    assert r.status_code == 200 and r.json()["version"] == 2 and r.json()["created"]
    same = await client.put(f"/api/policies/{pid}", json={"document": ENDER})
    assert same.json()["version"] == 2 and not same.json()["created"]
    versions = (await client.get(f"/api/policies/{pid}/versions")).json()
    assert [v["number"] for v in versions] == [1, 2]
    assert versions[1]["message"] == "v2" and versions[0]["content_hash"] != versions[1]["content_hash"]
    v1 = (await client.get(f"/api/policies/{pid}/versions/1")).json()
    assert v1["document"] == ECHO
    assert (await client.get(f"/api/policies/{pid}")).json()["document"] == ENDER


async def test_invalid_document_is_422_and_nothing_stored(client: httpx.AsyncClient) -> None:
    bad = {"dmpl": "1.0", "main": {"@akt": "`hi`"}}
    r = await client.post("/api/policies", json={"name": "bad", "document": bad})
    assert r.status_code == 422
    errors = r.json()["errors"]
    assert errors and errors[0]["pointer"].startswith("/main")
    assert any("@act" in (e.get("suggestion") or "") + e["message"] for e in errors)
    assert (await client.get("/api/policies")).json() == []
    pid = await make_policy(client, ECHO)
    r = await client.put(f"/api/policies/{pid}", json={"document": bad})
    assert r.status_code == 422
    assert len((await client.get(f"/api/policies/{pid}/versions")).json()) == 1


async def test_validate_endpoint(client: httpx.AsyncClient) -> None:
    ok = (await client.post("/api/validate", json={"document": ECHO})).json()
    assert ok["valid"] is True and ok["errors"] == []
    bad = (await client.post("/api/validate", json={"document": {"main": {"@hop": 0}}})).json()
    assert bad["valid"] is False and bad["errors"]
    assert set(bad) >= {"valid", "errors", "warnings"}


async def test_bad_requests_say_where(client: httpx.AsyncClient) -> None:
    r = await client.post("/api/policies", content=b'{"name": "x",\n "document": }',
                          headers={"content-type": "application/json"})
    assert r.status_code == 422
    msg = r.json()["errors"][0]["message"]
    assert "line 2" in msg and "malformed JSON" in msg
    r = await client.post("/api/policies", json={"name": 5, "document": ECHO})
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/name"
    r = await client.post("/api/policies", json={"document": ECHO})
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/name"
    r = await client.post("/api/policies", json={"name": "x", "document": ECHO, "extra": 1})
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/extra"


async def test_unknown_ids_and_duplicates(client: httpx.AsyncClient) -> None:
    assert (await client.get("/api/policies/999")).status_code == 404
    assert (await client.get("/api/policies/abc")).status_code == 422
    assert (await client.put("/api/policies/999", json={"document": ECHO})).status_code == 404
    pid = await make_policy(client, ECHO)
    assert (await client.get(f"/api/policies/{pid}/versions/7")).status_code == 404
    r = await client.post("/api/policies", json={"name": "echo", "document": ECHO})
    assert r.status_code == 409 and r.json()["errors"][0]["pointer"] == "/name"


async def test_auth_required(client: httpx.AsyncClient) -> None:
    for headers in ({"Authorization": ""}, {"Authorization": "Bearer wrong"},
                    {"Authorization": "Basic dGVzdA=="}):
        r = await client.get("/api/policies", headers=headers)
        assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer"
    assert (await client.get("/healthz", headers={"Authorization": ""})).status_code == 200
    spec = (await client.get("/openapi.json")).json()  # the docs' "Authorize" button
    assert spec["components"]["securitySchemes"]["HTTPBearer"]["scheme"] == "bearer"
    assert {"HTTPBearer": []} in spec["paths"]["/api/policies"]["get"]["security"]


async def test_size_limits(running: object) -> None:
    async with running(max_body_bytes=5000, max_document_bytes=2000) as (_app, c):  # type: ignore[operator]
        big = {**ECHO, "description": "x" * 3000}
        r = await c.post("/api/policies", json={"name": "big", "document": big})
        assert r.status_code == 413 and r.json()["errors"][0]["pointer"] == "/document"
        huge = {**ECHO, "description": "x" * 6000}
        r = await c.post("/api/policies", json={"name": "huge", "document": huge})
        assert r.status_code == 413 and "limit" in r.json()["errors"][0]["message"]
        assert (await c.get("/api/policies")).json() == []


async def test_patch_public_flag(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    r = await client.patch(f"/api/policies/{pid}", json={"public": True})
    assert r.status_code == 200 and r.json()["public"] is True


async def test_streamed_body_over_the_limit_is_413(running: object) -> None:
    async with running(max_body_bytes=1000) as (_app, c):  # type: ignore[operator]
        async def chunks():  # type: ignore[no-untyped-def]
            for _ in range(20):
                yield b"x" * 100

        r = await c.post("/api/validate", content=chunks(),
                         headers={"content-type": "application/json"})
        assert r.status_code == 413


async def test_cors_origins(running: object) -> None:
    async with running(cors_origins=["http://studio.example"]) as (_app, c):  # type: ignore[operator]
        r = await c.options("/api/policies", headers={
            "Origin": "http://studio.example", "Access-Control-Request-Method": "GET"})
        assert r.headers["access-control-allow-origin"] == "http://studio.example"
        r = await c.options("/api/policies", headers={
            "Origin": "http://evil.example", "Access-Control-Request-Method": "GET"})
        assert "access-control-allow-origin" not in r.headers


async def test_list_shows_the_latest_description(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, {**ECHO, "description": "Says back what it hears."}, name="e")
    await make_policy(client, ENDER, name="plain")
    listed = {p["name"]: p for p in (await client.get("/api/policies")).json()}
    assert listed["e"]["description"] == "Says back what it hears."
    assert listed["plain"]["description"] is None
    await client.put(f"/api/policies/{pid}", json={"document": {**ECHO, "description": "v2"}})
    listed = {p["name"]: p for p in (await client.get("/api/policies")).json()}
    assert (listed["e"]["description"], listed["e"]["version"]) == ("v2", 2)


async def test_delete_a_policy_with_its_sessions_tests_and_versions(
        client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO, name="gone")
    keep = await make_policy(client, ECHO, name="kept")
    await client.put(f"/api/policies/{pid}", json={"document": {**ECHO, "description": "2"}})
    live = (await client.post("/api/sessions", json={"policy_id": pid})).json()["id"]
    other = (await client.post("/api/sessions", json={"policy_id": keep})).json()["id"]
    test = {"name": "t", "seed": 0, "start": [], "steps": []}
    assert (await client.post(f"/api/policies/{pid}/tests", json=test)).status_code == 201
    assert (await client.delete(f"/api/policies/{pid}")).status_code == 204
    assert (await client.get(f"/api/policies/{pid}")).status_code == 404
    assert (await client.get(f"/api/policies/{pid}/versions")).status_code == 404
    assert (await client.get(f"/api/sessions/{live}")).status_code == 404
    gone = await client.post(f"/api/sessions/{live}/input", json={"text": "hi"})
    assert gone.status_code in (404, 409), gone.text
    assert [p["name"] for p in (await client.get("/api/policies")).json()] == ["kept"]
    assert (await client.get(f"/api/sessions/{other}")).status_code == 200
    # The name is free again; a second delete is a 404.
    await make_policy(client, ECHO, name="gone")
    missing = await client.delete(f"/api/policies/{pid}")
    assert missing.status_code == 404 and missing.json()["errors"][0]["code"] == "not_found"
