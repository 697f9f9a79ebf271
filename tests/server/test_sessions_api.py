"""Sessions in-process: turns, the log, acknowledgements, barge-in, limits, bad input."""

from __future__ import annotations

import asyncio
from typing import Any

import httpx
import pytest
from srv_helpers import acts, check_log, make_policy, make_session
from srv_policies import ECHO, ENDER, FAULTY, slow

pytestmark = pytest.mark.anyio


async def test_converse_and_read_the_log(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    s = await make_session(client, pid)
    assert s["status"] == "suspended" and acts(s["events"]) == ["say something"]
    r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "hello"})
    assert r.status_code == 200
    body = r.json()
    assert acts(body["events"]) == ["you said: hello", "say something"]
    assert [e["seq"] for e in body["events"]] == [2, 3]
    info = (await client.get(f"/api/sessions/{s['id']}")).json()
    assert info["status"] == "suspended" and info["version"] == 1 and info["path"]
    log = (await client.get(f"/api/sessions/{s['id']}/events")).json()["events"]
    assert [e["id"] for e in log] == list(range(1, len(log) + 1))
    assert [e["type"] for e in log] == ["start", "act", "turn", "input", "act", "act", "turn"]
    assert all(e["delivery"] == "delivered" for e in log if e["type"] == "act")
    tail = (await client.get(f"/api/sessions/{s['id']}/events", params={"after": 4})).json()
    assert [e["id"] for e in tail["events"]] == [5, 6, 7]


async def test_intent_input_and_end(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ENDER)
    s = await make_session(client, pid)
    r = (await client.post(f"/api/sessions/{s['id']}/input", json={"text": "hm"})).json()
    assert acts(r["events"]) == ["again", "hi"]
    r = (await client.post(f"/api/sessions/{s['id']}/input", json={"intent": "bye"})).json()
    assert r["status"] == "ended" and r["events"][-1] == {**r["events"][-1], "type": "end",
                                                          "result": "done"}
    late = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "hello?"})
    assert late.status_code == 409 and late.json()["errors"][0]["code"] == "session_ended"


async def test_runtime_error_is_an_event_and_session_lives_on(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, FAULTY)
    s = await make_session(client, pid)
    for _ in range(2):
        r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "x"})
        assert r.status_code == 200
        errors = [e for e in r.json()["events"] if e["type"] == "error"]
        assert errors and errors[0]["code"] == "zero_division" and errors[0]["pointer"]


async def test_ack_mode_pending_acts_are_cancelled_by_next_input(
    client: httpx.AsyncClient,
) -> None:
    pid = await make_policy(client, ECHO)
    s = await make_session(client, pid, ack=True)
    sid = s["id"]
    r = (await client.post(f"/api/sessions/{sid}/input", json={"text": "a"})).json()
    # The opening act was never acknowledged, so this input cancelled it.
    assert r["events"][0] == {**r["events"][0], "type": "cancelled", "seqs": [1]}
    assert [e["seq"] for e in r["events"] if e["type"] == "act"] == [2, 3]
    assert (await client.post(f"/api/sessions/{sid}/ack", json={"seq": 2})).json() == {
        "acked_seq": 2}
    info = (await client.get(f"/api/sessions/{sid}")).json()
    assert info["pending_seqs"] == [3]
    r = (await client.post(f"/api/sessions/{sid}/input", json={"text": "b"})).json()
    assert r["events"][0] == {**r["events"][0], "type": "cancelled", "seqs": [3]}
    assert acts(r["events"]) == ["you said: b", "say something"]
    log = (await client.get(f"/api/sessions/{sid}/events")).json()["events"]
    delivery = {e["seq"]: e["delivery"] for e in log if e["type"] == "act"}
    assert delivery == {1: "cancelled", 2: "acknowledged", 3: "cancelled", 4: "pending",
                        5: "pending"}
    bad = await client.post(f"/api/sessions/{sid}/ack", json={"seq": 99})
    assert bad.status_code == 422 and bad.json()["errors"][0]["pointer"] == "/seq"


async def test_barge_in_stops_a_running_turn(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, slow(steps=40))
    s = await make_session(client, pid)
    url = f"/api/sessions/{s['id']}/input"
    first = asyncio.create_task(client.post(url, json={"text": "go"}))
    await asyncio.sleep(0.15)
    second = await client.post(url, json={"text": "stop"})
    r1 = (await first).json()
    r2 = second.json()
    assert r1["outcome"] == "interrupted" and r1["status"] == "running"
    assert acts(r1["events"]) == ["working"]
    assert r2["events"][0]["type"] == "cancelled"
    assert r2["events"][0]["seqs"] == [e["seq"] for e in r1["events"] if e["type"] == "act"]
    assert r2["outcome"] == "done" and r2["status"] == "suspended"
    log = (await client.get(f"/api/sessions/{s['id']}/events")).json()["events"]
    inputs = [e["text"] for e in log if e["type"] == "input"]
    assert inputs == ["go", "stop"]
    seqs = [e["seq"] for e in log if e["type"] == "act"]
    assert seqs == sorted(set(seqs))


async def test_inputs_are_processed_in_arrival_order(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    s = await make_session(client, pid)
    url = f"/api/sessions/{s['id']}/input"
    results = await asyncio.gather(*(client.post(url, json={"text": f"m{i}"}) for i in range(12)))
    assert all(r.status_code == 200 for r in results)
    log = (await client.get(f"/api/sessions/{s['id']}/events")).json()["events"]
    outcomes = check_log(log)
    assert sorted(outcomes) == sorted(r.json()["input_id"] for r in results)
    for r in results:
        body = r.json()
        assert outcomes[body["input_id"]] == body["outcome"]
        mine = [{k: v for k, v in e.items() if k != "delivery"} for e in log
                if e.get("input_id") == body["input_id"]
                and e["type"] in ("act", "cancelled", "error", "diagnostic", "end")]
        assert mine == body["events"]
    # Echoes come in arrival order (an interrupted turn may lose its own).
    texts = [e["text"] for e in log if e["type"] == "input"]
    said = [e["payload"][len("you said: "):] for e in log
            if e["type"] == "act" and e["payload"].startswith("you said")]
    assert said == [t for t in texts if t in said]


async def test_unknown_and_bad_session_requests(client: httpx.AsyncClient) -> None:
    assert (await client.get("/api/sessions/nope")).status_code == 404
    assert (await client.get("/api/sessions/nope/events")).status_code == 404
    r = await client.post("/api/sessions/nope/input", json={"text": "x"})
    assert r.status_code == 404
    assert (await client.post("/api/sessions/nope/ack", json={"seq": 1})).status_code == 404
    assert (await client.delete("/api/sessions/nope")).status_code == 404
    r = await client.post("/api/sessions", json={"policy_id": 42})
    assert r.status_code == 404 and r.json()["errors"][0]["pointer"] == "/policy_id"
    pid = await make_policy(client, ECHO)
    r = await client.post("/api/sessions", json={"policy_id": pid, "version": 3})
    assert r.status_code == 404
    s = await make_session(client, pid)
    r = await client.post(f"/api/sessions/{s['id']}/input", json={})
    assert r.status_code == 422 and "text" in r.json()["errors"][0]["message"]
    r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": 3})
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/text"
    r = await client.get(f"/api/sessions/{s['id']}/events", params={"after": -1})
    assert r.status_code == 422 and r.json()["errors"][0]["in"] == "query"


async def test_delete_session(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    s = await make_session(client, pid)
    assert (await client.delete(f"/api/sessions/{s['id']}")).status_code == 204
    assert (await client.get(f"/api/sessions/{s['id']}")).status_code == 404
    r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "x"})
    assert r.status_code == 404


async def test_flood_is_429(running: Any) -> None:
    async with running(inputs_per_second=1.0, input_burst=3) as (_app, c):
        pid = await make_policy(c, ECHO)
        s = await make_session(c, pid)
        codes = [(await c.post(f"/api/sessions/{s['id']}/input", json={"text": "x"})).status_code
                 for _ in range(5)]
        assert codes[:3] == [200, 200, 200] and codes[3:] == [429, 429]
        r = await c.post(f"/api/sessions/{s['id']}/input", json={"text": "x"})
        assert int(r.headers["retry-after"]) >= 1
        log = (await c.get(f"/api/sessions/{s['id']}/events")).json()["events"]
        assert len([e for e in log if e["type"] == "input"]) == 3


async def test_idle_sessions_unload_and_reload(running: Any) -> None:
    async with running(idle_unload_seconds=0.05) as (app, c):
        pid = await make_policy(c, ECHO)
        s = await make_session(c, pid)
        await c.post(f"/api/sessions/{s['id']}/input", json={"text": "one"})
        for _ in range(100):
            if app.state.services.runtime.live == 0:
                break
            await asyncio.sleep(0.02)
        assert app.state.services.runtime.live == 0
        r = (await c.post(f"/api/sessions/{s['id']}/input", json={"text": "two"})).json()
        assert acts(r["events"]) == ["you said: two", "say something"]
        assert [e["seq"] for e in r["events"]] == [4, 5]


async def test_restart_continues_sessions(running: Any) -> None:
    async with running() as (_app, c):
        pid = await make_policy(c, ECHO)
        s = await make_session(c, pid)
        await c.post(f"/api/sessions/{s['id']}/input", json={"text": "one"})
    async with running() as (_app, c):
        r = (await c.post(f"/api/sessions/{s['id']}/input", json={"text": "two"})).json()
        assert acts(r["events"]) == ["you said: two", "say something"]
        assert [e["seq"] for e in r["events"]] == [4, 5]
