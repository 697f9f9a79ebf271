"""A policy's saved test conversations: each endpoint, its bad inputs, and the cascade."""

from __future__ import annotations

from typing import Any

import httpx
import pytest
from conftest import Running
from sqlalchemy import delete, func, select
from srv_helpers import acts, make_policy
from srv_policies import ECHO, ENDER

from server.db.models import Policy, PolicyTest

pytestmark = pytest.mark.anyio

SAYS_HI: dict[str, Any] = {
    "name": "says hi",
    "seed": 3,
    "start": ["say something"],
    "steps": [
        {"input": {"text": "hi"}, "acts": ["you said: hi"]},
        {"input": {"text": "yo", "intent": "greet"}, "acts": [{"text": "x", "n": None}, 1.5]},
    ],
}


def _conversation(t: dict[str, Any]) -> dict[str, Any]:
    return {k: t[k] for k in ("name", "seed", "start", "steps")}


async def _create(client: httpx.AsyncClient, pid: int, body: dict[str, Any]) -> dict[str, Any]:
    r = await client.post(f"/api/policies/{pid}/tests", json=body)
    assert r.status_code == 201, r.text
    out: dict[str, Any] = r.json()
    return out


async def test_create_get_list_replace_delete(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    base = f"/api/policies/{pid}/tests"
    assert (await client.get(base)).json() == []
    made = await _create(client, pid, SAYS_HI)
    assert _conversation(made) == SAYS_HI  # payloads come back as sent, nulls included
    assert made["policy_id"] == pid and made["created_at"] == made["updated_at"]
    assert (await client.get(f"{base}/{made['id']}")).json() == made
    second = await _create(client, pid, {"name": "empty", "seed": 0, "start": [], "steps": []})
    assert [t["name"] for t in (await client.get(base)).json()] == ["says hi", "empty"]

    changed = {**SAYS_HI, "name": "says hi twice", "seed": 4, "steps": SAYS_HI["steps"][:1]}
    r = await client.put(f"{base}/{made['id']}", json=changed)
    assert r.status_code == 200, r.text
    assert _conversation(r.json()) == changed and r.json()["id"] == made["id"]
    assert r.json()["created_at"] == made["created_at"]
    assert r.json()["updated_at"] >= made["updated_at"]
    assert _conversation((await client.get(f"{base}/{made['id']}")).json()) == changed

    r = await client.delete(f"{base}/{made['id']}")
    assert r.status_code == 204 and r.content == b""
    assert (await client.get(f"{base}/{made['id']}")).status_code == 404
    assert [t["id"] for t in (await client.get(base)).json()] == [second["id"]]


async def test_a_recorded_conversation_is_stored_as_the_session_gave_it(
        client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    started = (await client.post("/api/sessions", json={"policy_id": pid, "seed": 5})).json()
    answer = (await client.post(f"/api/sessions/{started['id']}/input",
                                json={"text": "cake"})).json()
    body = {"name": "cake", "seed": 5, "start": acts(started["events"]),
            "steps": [{"input": {"text": "cake"}, "acts": acts(answer["events"])}]}
    made = await _create(client, pid, body)
    assert made["start"] == ["say something"]
    assert made["steps"] == [{"input": {"text": "cake"}, "acts": ["you said: cake", "say something"]}]


async def test_tests_belong_to_their_policy(client: httpx.AsyncClient) -> None:
    echo = await make_policy(client, ECHO)
    ender = await make_policy(client, ENDER)
    made = await _create(client, echo, SAYS_HI)
    # The same name in another policy is another test.
    other = await _create(client, ender, SAYS_HI)
    assert other["id"] != made["id"]
    assert [t["id"] for t in (await client.get(f"/api/policies/{ender}/tests")).json()] == [
        other["id"]]
    wrong = f"/api/policies/{ender}/tests/{made['id']}"
    assert (await client.get(wrong)).status_code == 404
    assert (await client.put(wrong, json=SAYS_HI)).status_code == 404
    assert (await client.delete(wrong)).status_code == 404
    assert (await client.get(f"/api/policies/{echo}/tests/{made['id']}")).status_code == 200


async def test_missing_policy_or_test_is_404(client: httpx.AsyncClient) -> None:
    missing = "/api/policies/999/tests"
    for r in (await client.get(missing), await client.post(missing, json=SAYS_HI),
              await client.get(f"{missing}/1"), await client.put(f"{missing}/1", json=SAYS_HI),
              await client.delete(f"{missing}/1")):
        assert r.status_code == 404, r.text
        assert r.json()["errors"][0]["code"] == "not_found"
        assert "policy" in r.json()["errors"][0]["message"]
    pid = await make_policy(client, ECHO)
    base = f"/api/policies/{pid}/tests"
    for r in (await client.get(f"{base}/7"), await client.put(f"{base}/7", json=SAYS_HI),
              await client.delete(f"{base}/7")):
        assert r.status_code == 404, r.text
        assert r.json()["errors"][0]["message"] == f"no test of policy {pid} with id 7"
    assert (await client.get(base)).json() == []


async def test_a_taken_name_is_409(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    base = f"/api/policies/{pid}/tests"
    first = await _create(client, pid, SAYS_HI)
    r = await client.post(base, json={**SAYS_HI, "seed": 9})
    assert r.status_code == 409
    assert r.json()["errors"] == [{"pointer": "/name", "code": "conflict",
                                   "message": "this policy has a test named 'says hi'"}]
    second = await _create(client, pid, {**SAYS_HI, "name": "other"})
    r = await client.put(f"{base}/{second['id']}", json=SAYS_HI)
    assert r.status_code == 409 and r.json()["errors"][0]["pointer"] == "/name"
    # Keeping its own name is no conflict.
    r = await client.put(f"{base}/{first['id']}", json={**SAYS_HI, "seed": 1})
    assert r.status_code == 200 and r.json()["seed"] == 1
    stored = (await client.get(base)).json()
    assert [(t["name"], t["seed"]) for t in stored] == [("says hi", 1), ("other", 3)]


@pytest.mark.parametrize(("body", "pointer"), [
    ({k: v for k, v in SAYS_HI.items() if k != "name"}, "/name"),
    ({k: v for k, v in SAYS_HI.items() if k != "seed"}, "/seed"),
    ({k: v for k, v in SAYS_HI.items() if k != "start"}, "/start"),
    ({k: v for k, v in SAYS_HI.items() if k != "steps"}, "/steps"),
    ({**SAYS_HI, "name": ""}, "/name"),
    ({**SAYS_HI, "name": "x" * 201}, "/name"),
    ({**SAYS_HI, "seed": -1}, "/seed"),
    ({**SAYS_HI, "seed": 2**31}, "/seed"),
    ({**SAYS_HI, "seed": "3"}, "/seed"),
    ({**SAYS_HI, "start": "say something"}, "/start"),
    ({**SAYS_HI, "extra": 1}, "/extra"),
    ({**SAYS_HI, "steps": [{"input": {}, "acts": []}]}, "/steps/0/input"),
    ({**SAYS_HI, "steps": [{"input": {"text": 5}, "acts": []}]}, "/steps/0/input/text"),
    ({**SAYS_HI, "steps": [{"input": {"text": "a", "x": 1}, "acts": []}]}, "/steps/0/input/x"),
    ({**SAYS_HI, "steps": [{"input": {"text": "a"}}]}, "/steps/0/acts"),
    ({**SAYS_HI, "steps": [{"input": {"text": "a"}, "acts": {}}]}, "/steps/0/acts"),
    ({**SAYS_HI, "steps": {"input": {"text": "a"}, "acts": []}}, "/steps"),
    ([SAYS_HI], ""),
])
async def test_a_malformed_body_is_422_with_its_pointer(
        client: httpx.AsyncClient, body: Any, pointer: str) -> None:
    pid = await make_policy(client, ECHO)
    made = await _create(client, pid, {**SAYS_HI, "name": "kept"})
    for r in (await client.post(f"/api/policies/{pid}/tests", json=body),
              await client.put(f"/api/policies/{pid}/tests/{made['id']}", json=body)):
        assert r.status_code == 422, r.text
        assert pointer in [e["pointer"] for e in r.json()["errors"]], r.json()
    assert [_conversation(t) for t in (await client.get(f"/api/policies/{pid}/tests")).json()] \
        == [{**SAYS_HI, "name": "kept"}]


async def test_numbers_json_cannot_hold_and_broken_json_are_422(
        client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    base = f"/api/policies/{pid}/tests"
    headers = {"content-type": "application/json"}
    sent = (b'{"name": "n", "seed": 0, "start": [], "steps": [{"input": {"text": "a"},'
            b' "acts": ["ok", {"x/y": [NaN]}]}]}')
    r = await client.post(base, content=sent, headers=headers)
    assert r.status_code == 422
    assert r.json()["errors"][0]["pointer"] == "/steps/0/acts/1/x~1y/0"
    r = await client.post(base, content=b'{"name": "n", "seed": 0, "start": [Infinity], '
                          b'"steps": []}', headers=headers)
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/start/0"
    r = await client.post(base, content=b'{"name": "n",\n "seed": }', headers=headers)
    assert r.status_code == 422 and "line 2" in r.json()["errors"][0]["message"]
    assert (await client.get(base)).json() == []


async def test_bad_ids_in_the_path_are_422(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    for path in ("/api/policies/abc/tests", f"/api/policies/{pid}/tests/abc",
                 f"/api/policies/{2**40}/tests", f"/api/policies/{pid}/tests/{2**40}",
                 f"/api/policies/{pid}/tests/0"):
        r = await client.get(path)
        assert r.status_code == 422, (path, r.text)
        assert r.json()["errors"][0]["in"] == "path"


async def test_the_token_and_the_body_limit_apply(running: Running) -> None:
    async with running(max_body_bytes=2000) as (_app, client):
        pid = await make_policy(client, ECHO)
        base = f"/api/policies/{pid}/tests"
        assert (await client.get(base, headers={"Authorization": "Bearer nope"})).status_code \
            == 401
        r = await client.post(base, json=SAYS_HI, headers={"Authorization": "Bearer nope"})
        assert r.status_code == 401
        big = {**SAYS_HI, "start": ["x" * 3000]}
        assert (await client.post(base, json=big)).status_code == 413
        assert (await client.get(base)).json() == []


async def test_deleting_the_policy_deletes_its_tests(running: Running) -> None:
    async with running() as (app, client):
        doomed = await make_policy(client, ECHO)
        kept = await make_policy(client, ENDER)
        await _create(client, doomed, SAYS_HI)
        await _create(client, doomed, {**SAYS_HI, "name": "two"})
        survivor = await _create(client, kept, SAYS_HI)
        db = app.state.services.db
        with db.write() as s, s.begin():
            s.execute(delete(Policy).where(Policy.id == doomed))
        with db.read() as s:
            owners = s.execute(select(PolicyTest.policy_id, func.count()).group_by(
                PolicyTest.policy_id)).all()
        assert [tuple(o) for o in owners] == [(kept, 1)]
        assert (await client.get(f"/api/policies/{doomed}/tests")).status_code == 404
        assert (await client.get(f"/api/policies/{kept}/tests")).json() == [survivor]
