"""Plan explanations in the log, and sessions that run on a draft document."""

from __future__ import annotations

import asyncio
from typing import Any

import httpx
import pytest
from sqlalchemy import func, select
from srv_helpers import acts, check_log, make_policy
from srv_policies import ECHO, PLANNER, slow

from server._core import content_hash
from server.db.models import DocumentRow

pytestmark = pytest.mark.anyio


def _types(events: list[dict[str, Any]]) -> list[str]:
    return [e["type"] for e in events]


async def test_plans_and_warnings_are_turn_events_and_logged(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, PLANNER)
    s = (await client.post("/api/sessions", json={"policy_id": pid, "seed": 0})).json()
    assert _types(s["events"]) == ["act", "plan"]
    plan = s["events"][1]
    assert plan["pointer"] == "/main" and plan["chosen"] == 0 and plan["horizon"] == 1
    assert plan["reason"].startswith("Chose branch 1 (ask)") and plan["branches"]
    turns = [s]
    r = (await client.post(f"/api/sessions/{s['id']}/input", json={"text": "yo"})).json()
    turns.append(r)
    # Acts first, then the slice's trace (the machine keeps them apart).
    assert _types(r["events"]) == ["act", "act", "warning", "plan"]
    warning = r["events"][2]
    assert warning["code"] == "unbound_symbol" and warning["name"] == "later"
    r = (await client.post(f"/api/sessions/{s['id']}/input", json={"text": "help"})).json()
    turns.append(r)
    assert acts(r["events"]) == ["help!", "hi"]
    replan = next(e for e in r["events"] if e["type"] == "replan")
    assert replan["switch"] == "handler" and (replan["recorded"], replan["chosen"]) == (0, 1)
    assert replan["reason"] == ("Switched to branch 2 (help) because it handles the user's "
                                "input; branch 1 (ask) was under way.")
    log = (await client.get(f"/api/sessions/{s['id']}/events")).json()["events"]
    check_log(log)
    # The log holds exactly what each response said, in the same order.
    for turn in turns:
        mine = [{k: v for k, v in e.items() if k != "delivery"} for e in log
                if e.get("input_id") == turn.get("input_id") and e["type"] not in
                ("start", "input", "turn")]
        assert mine == turn["events"]
    assert all(e["input_id"] for e in log if e["type"] == "replan")


async def test_session_on_a_draft(client: httpx.AsyncClient) -> None:
    r = await client.post("/api/sessions", json={"document": ECHO, "seed": 3})
    assert r.status_code == 201, r.text
    s = r.json()
    assert s["draft"] is True and s["policy_id"] is None and s["version"] is None
    assert s["document_hash"] == content_hash(ECHO) and s["seed"] == 3
    assert acts(s["events"]) == ["say something"]
    r = (await client.post(f"/api/sessions/{s['id']}/input", json={"text": "hi"})).json()
    assert acts(r["events"]) == ["you said: hi", "say something"]
    info = (await client.get(f"/api/sessions/{s['id']}")).json()
    assert info["draft"] is True and info["policy_id"] is None and info["path"]
    log = (await client.get(f"/api/sessions/{s['id']}/events")).json()["events"]
    assert log[0]["type"] == "start" and log[0]["draft"] is True
    check_log(log)
    assert (await client.get("/api/policies")).json() == []  # a draft is not a policy


async def test_drafts_are_stored_once_by_content(running: Any) -> None:
    async with running() as (app, c):
        for seed in (1, 2):
            assert (await c.post("/api/sessions", json={"document": ECHO,
                                                        "seed": seed})).status_code == 201
        with app.state.services.db.read() as s:
            assert s.scalar(select(func.count()).select_from(DocumentRow)) == 1


async def test_bad_draft_requests(running: Any) -> None:
    async with running() as (app, c):
        bad = {"dmpl": "1.0", "main": {"@akt": "`hi`"}}
        r = await c.post("/api/sessions", json={"document": bad})
        assert r.status_code == 422
        assert r.json()["errors"][0]["pointer"].startswith("/main")
        with app.state.services.db.read() as s:
            assert s.scalar(select(func.count()).select_from(DocumentRow)) == 0
        assert (await c.get("/api/sessions")).json() == []
        pid = await make_policy(c, ECHO)
        for body in ({}, {"policy_id": pid, "document": ECHO}, {"document": ECHO, "version": 1},
                     {"document": None}):
            r = await c.post("/api/sessions", json=body)
            assert r.status_code == 422, body
            assert r.json()["errors"][0]["message"]
        big = {**ECHO, "description": "x" * 2000}
        async with running(max_document_bytes=1000) as (_app, small):
            r = await small.post("/api/sessions", json={"document": big})
            assert r.status_code == 413 and r.json()["errors"][0]["pointer"] == "/document"


async def test_draft_session_barge_in_and_restart(running: Any) -> None:
    async with running() as (_app, c):
        s = (await c.post("/api/sessions", json={"document": slow(steps=40), "seed": 0})).json()
        url = f"/api/sessions/{s['id']}/input"
        first = asyncio.create_task(c.post(url, json={"text": "go"}))
        await asyncio.sleep(0.15)
        second = (await c.post(url, json={"text": "stop"})).json()
        assert (await first).json()["outcome"] == "interrupted"
        assert second["events"][0]["type"] == "cancelled"
    async with running() as (_app, c):  # a new process: the draft comes from the database
        r = (await c.post(url, json={"text": "again"})).json()
        assert r["outcome"] == "done" and acts(r["events"])[0] == "working"
        assert (await c.get(f"/api/sessions/{s['id']}")).json()["draft"] is True
        check_log((await c.get(f"/api/sessions/{s['id']}/events")).json()["events"])
