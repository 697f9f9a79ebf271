"""``max_state_bytes``: a turn whose state would pass it is not kept (issue 12 item 1)."""

from __future__ import annotations

from typing import Any

import pytest
from conftest import Running
from srv_helpers import acts, make_policy, make_session

pytestmark = pytest.mark.anyio

# Each input "grow" binds a list of 2 000 numbers shared 50 times (≈ 100 000 elements written
# out), far more than the 20 000 characters these tests allow; "small" binds a short list.
GROWER: dict[str, Any] = {
    "dmpl": "1.0",
    "main": {"@do": [
        {"once": True, "@act": "`ready`"},
        {"await": ["input"], "@fork": [
            {"if": ["input", "`grow`"], "@do": [
                {"@set": "`r`", "val": ["range", 0, 2000]},
                {"@set": "`big`", "val": ["", *["r"] * 50]},
                {"@act": "`grown`"},
            ]},
            {"@do": [{"@set": "`small`", "val": ["range", 0, 5]}, {"@act": "`kept`"}]},
        ]},
    ]},
}


async def test_a_turn_past_the_cap_ends_with_an_error_and_keeps_the_state(running: Running) -> None:
    async with running(max_state_bytes=20_000) as (_app, client):
        pid = await make_policy(client, GROWER)
        s = await make_session(client, pid)
        sid = s["id"]
        before = (await client.get(f"/api/sessions/{sid}")).json()
        r = await client.post(f"/api/sessions/{sid}/input", json={"text": "grow"})
        assert r.status_code == 200
        body = r.json()
        assert acts(body["events"]) == []  # the turn was not kept: nor were its acts
        errors = [e for e in body["events"] if e["type"] == "error"]
        assert [e["code"] for e in errors] == ["state_too_large"]
        assert "max_state_bytes = 20000" in errors[0]["message"] and "20000 characters" in errors[0]["message"]
        after = (await client.get(f"/api/sessions/{sid}")).json()
        assert after["variables"] == before["variables"] and "big" not in after["variables"]
        assert (after["status"], after["turns"], after["path"]) == (
            before["status"], before["turns"], before["path"])
        # the session goes on from its previous state
        r = await client.post(f"/api/sessions/{sid}/input", json={"text": "anything"})
        assert acts(r.json()["events"]) == ["kept"]
        info = (await client.get(f"/api/sessions/{sid}")).json()
        assert info["variables"]["small"] == [0, 1, 2, 3, 4] and "big" not in info["variables"]
        log = (await client.get(f"/api/sessions/{sid}/events")).json()["events"]
        closing = [e for e in log if e["type"] == "turn"]
        assert [e["outcome"] for e in closing] == ["done", "not_kept", "done"]


async def test_a_start_turn_past_the_cap_stores_no_session(running: Running) -> None:
    eager = {"dmpl": "1.0", "main": {"@do": [
        {"@set": "`r`", "val": ["range", 0, 2000]},
        {"@set": "`big`", "val": ["", *["r"] * 50]},
        {"await": ["input"], "@pop": None},
    ]}}
    async with running(max_state_bytes=20_000) as (_app, client):
        pid = await make_policy(client, eager)
        r = await client.post("/api/sessions", json={"policy_id": pid})
        assert r.status_code == 422
        assert r.json()["errors"][0]["code"] == "state_too_large"
        listed = (await client.get("/api/sessions", params={"policy_id": pid})).json()
        assert listed == []


async def test_the_default_cap_lets_ordinary_sessions_run(running: Running) -> None:
    async with running() as (_app, client):
        pid = await make_policy(client, GROWER)
        s = await make_session(client, pid)
        r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "grow"})
        assert acts(r.json()["events"]) == ["grown"]


async def test_a_state_nested_past_100_levels_is_not_kept(running: Running) -> None:
    # Programs are validated to 100 levels, but operators can build deeper values at run time:
    # once stored, such a state broke every read of the session (pydantic's serialiser).
    nester = {"dmpl": "1.0", "main": {"@do": [
        {"@def": ["", "`wrap`", "`v`", "`k`"], "val": {"@do": [
            {"if": ["<=", "k", 0], "@pop": "v"}, {"@pop": ["wrap", ["", "v"], ["-", "k", 1]]}]}},
        {"once": True, "@act": "`ready`"},
        {"await": ["input"], "@fork": [
            {"if": ["input", "`deep`"], "@do": [
                *[{"@set": "`x`", "val": ["wrap", "x", 150]} for _ in range(3)],
                {"@act": "`built`"}]},
            {"@act": "`kept`"},
        ]},
    ]}}
    async with running() as (_app, client):
        pid = await make_policy(client, nester)
        s = await make_session(client, pid)
        r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "deep"})
        assert r.status_code == 200
        assert [e["code"] for e in r.json()["events"] if e["type"] == "error"] == ["state_too_large"]
        info = await client.get(f"/api/sessions/{s['id']}")
        assert info.status_code == 200 and "x" not in info.json()["variables"]
        assert (await client.get(f"/api/sessions/{s['id']}/events")).status_code == 200
        r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "other"})
        assert acts(r.json()["events"]) == ["kept"]
