"""How an input is stored: with its turn when the session is idle, first otherwise."""

from __future__ import annotations

import asyncio
import gc
import logging
import threading
from typing import Any

import httpx
import psycopg
import pytest
from conftest import Running
from fastapi import FastAPI
from sqlalchemy import func, select
from srv_helpers import acts, check_log, make_policy, make_session
from srv_policies import ECHO, ENDER, slow

from server.db.models import InputRow, iso
from server.runtime._store import INPUT_ORDER_LOCK, insert_input, store_input

pytestmark = pytest.mark.anyio


def _inputs(app: FastAPI, sid: str) -> list[InputRow]:
    with app.state.services.db.read() as s:
        return list(s.scalars(select(InputRow).where(InputRow.session_id == sid)
                              .order_by(InputRow.id)))


async def _log(client: httpx.AsyncClient, sid: str) -> list[dict[str, Any]]:
    events: list[dict[str, Any]] = (
        await client.get(f"/api/sessions/{sid}/events")).json()["events"]
    return events


async def test_idle_input_is_stored_done_with_its_turn(running: Running) -> None:
    async with running() as (app, client):
        s = await make_session(client, await make_policy(client, ECHO))
        for text in ("one", "two"):
            r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": text})
            assert r.status_code == 200 and r.json()["outcome"] == "done"
        log = await _log(client, s["id"])
        check_log(log)
        rows = _inputs(app, s["id"])
        assert [(r.text, r.status, r.outcome) for r in rows] == [
            ("one", "done", "done"), ("two", "done", "done")]
        for row in rows:
            mine = [e for e in log if e.get("input_id") == row.id]
            assert (mine[0]["type"], mine[-1]["type"]) == ("input", "turn")
            assert (row.first_event, row.last_event) == (mine[0]["id"], mine[-1]["id"])
            assert row.done_at is not None and iso(row.received_at) <= iso(row.done_at)
        assert [e["input_id"] for e in log if e["type"] == "input"] == [r.id for r in rows]


async def test_older_pending_input_runs_first(running: Running) -> None:
    async with running() as (app, client):
        s = await make_session(client, await make_policy(client, ECHO))
        # An input stored but not run (e.g. received by another process): it goes first.
        early = await asyncio.to_thread(insert_input, app.state.services.db, s["id"],
                                        "early", None)
        r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "late"})
        assert r.status_code == 200 and r.json()["input_id"] > early
        assert acts(r.json()["events"]) == ["you said: late", "say something"]
        log = await _log(client, s["id"])
        outcomes = check_log(log)
        assert list(outcomes) == [early, r.json()["input_id"]]
        said = [e["payload"] for e in log if e["type"] == "act"]
        assert said == ["say something", "you said: early", "say something",
                        "you said: late", "say something"]


async def test_input_ids_are_committed_in_order(running: Running) -> None:
    """An input stored while an older one is still uncommitted waits for it, so a turn
    never sees a younger input without the older ones (two processes, one database)."""
    async with running() as (app, client):
        s = await make_session(client, await make_policy(client, ECHO))
        db = app.state.services.db

        def committed(input_id: int) -> bool:
            with db.read() as r:
                return r.get(InputRow, input_id) is not None

        seen: dict[str, Any] = {}

        def second() -> None:
            seen["id"] = insert_input(db, s["id"], "second", None)
            seen["older visible"] = committed(first)

        with db.write_conn() as conn, conn.begin():
            first = store_input(conn, db.hot, s["id"], "first", None)
            other = threading.Thread(target=second)
            other.start()
            other.join(timeout=0.5)  # it must not finish while ``first`` is uncommitted
        other.join(timeout=30)
        assert not other.is_alive()
        assert seen == {"id": first + 1, "older visible": True}


async def test_long_turn_stores_its_input_before_it_ends(running: Running) -> None:
    async with running(slice_ms=5) as (app, client):
        s = await make_session(client, await make_policy(client, slow(steps=8, n=20000)))
        post = asyncio.create_task(
            client.post(f"/api/sessions/{s['id']}/input", json={"text": "go"}))
        seen: list[InputRow] = []
        for _ in range(400):
            seen = _inputs(app, s["id"])
            if seen or post.done():
                break
            await asyncio.sleep(0.005)
        r = await post
        assert r.status_code == 200 and acts(r.json()["events"])[-1] == "ready"
        # Seen while the turn ran: stored, not yet processed.
        assert [(x.text, x.status) for x in seen] == [("go", "pending")]
        assert [(x.status, x.outcome) for x in _inputs(app, s["id"])] == [("done", "done")]
        check_log(await _log(client, s["id"]))


async def test_input_to_ended_session_stores_nothing(running: Running,
                                                      caplog: pytest.LogCaptureFixture) -> None:
    async with running() as (app, client):
        s = await make_session(client, await make_policy(client, ENDER))
        r = await client.post(f"/api/sessions/{s['id']}/input", json={"intent": "bye"})
        assert r.json()["status"] == "ended"
        late = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "more"})
        assert late.status_code == 409
        with app.state.services.db.read() as db:
            count = db.scalar(select(func.count()).select_from(InputRow)
                              .where(InputRow.session_id == s["id"]))
        assert count == 1
        missing = await client.post("/api/sessions/nope/input", json={"text": "x"})
        assert missing.status_code == 404
    # A client's mistake, answered 409/404: not a server error with a traceback in the log.
    assert not [r for r in caplog.records if r.levelno >= logging.ERROR], caplog.text


async def test_start_on_a_version_and_on_missing_ones(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    changed = {**ECHO, "main": {"@do": [{"@act": "`v2`"}, {"await": ["input"], "@act": "`x`"}]}}
    r = await client.put(f"/api/policies/{pid}", json={"document": changed})
    assert r.status_code == 200
    latest = await client.post("/api/sessions", json={"policy_id": pid})
    assert latest.status_code == 201 and latest.json()["version"] == 2
    assert acts(latest.json()["events"]) == ["v2"]
    first = await client.post("/api/sessions", json={"policy_id": pid, "version": 1})
    assert acts(first.json()["events"]) == ["say something"]
    log = await _log(client, first.json()["id"])
    assert log[0] == {**log[0], "type": "start", "policy_id": pid, "version": 1}
    for body, message in (({"policy_id": pid, "version": 3}, f"policy {pid} has no version 3"),
                          ({"policy_id": 999}, "no policy with id 999")):
        r = await client.post("/api/sessions", json=body)
        assert r.status_code == 404
        assert r.json()["errors"][0]["message"] == message
        assert r.json()["errors"][0]["pointer"] == "/policy_id"


async def test_compiled_programs_leave_the_collectors_full_passes(
    client: httpx.AsyncClient,
) -> None:
    frozen = gc.get_freeze_count()
    assert frozen > 0  # the startup froze the framework's objects
    draft = {**ECHO, "name": f"unique {frozen}"}  # a program not compiled before
    r = await client.post("/api/sessions", json={"document": draft})
    assert r.status_code == 201
    assert gc.get_freeze_count() > frozen


# Doubles ``n`` (from 2**62) on every input and says it: past three inputs ``n`` no longer
# fits 64 bits, which the state's JSON encoding must carry exactly.
DOUBLER: dict[str, Any] = {
    "dmpl": "1.0",
    "name": "doubler",
    "fluents": {"n": 4611686018427387904},
    "main": {"await": ["input"], "@do": [
        {"@set": "`n`", "val": ["*", "n", 2]},
        {"@act": ["to_str", "n"]},
    ]},
}


async def test_state_keeps_integers_past_64_bits(running: Running) -> None:
    async with running(idle_unload_seconds=0.05) as (app, client):
        s = await make_session(client, await make_policy(client, DOUBLER))
        said = []
        for _ in range(4):
            for _wait in range(100):  # unloaded between inputs: each turn reloads the state
                if app.state.services.runtime.live == 0:
                    break
                await asyncio.sleep(0.02)
            r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "more"})
            assert r.status_code == 200, r.text
            said += acts(r.json()["events"])
        assert said == [str(2**62 * 2**k) for k in range(1, 5)]
        details = (await client.get(f"/api/sessions/{s['id']}")).json()
        assert details["variables"]["n"] == 2**66


@pytest.mark.parametrize("db_url", ["postgresql"], indirect=True)
async def test_postgres_idle_input_is_stored_with_its_turn(running: Running,
                                                           db_url: str) -> None:
    """On PostgreSQL too an idle session's input is written in its turn's transaction:
    nothing announces it as pending. When another process holds the session's row (it is
    running a turn there), the input is stored first, so that it can barge in there."""
    async with running() as (app, client):
        s = await make_session(client, await make_policy(client, ECHO))
        async with await psycopg.AsyncConnection.connect(db_url, autocommit=True) as ear:
            await ear.execute("LISTEN dmpl_input")
            r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "one"})
            assert r.status_code == 200 and r.json()["outcome"] == "done"
            await ear.execute("SELECT 1")  # (notifications are read with a round trip)
            assert [n async for n in ear.notifies(timeout=0.3)] == []

            async with await psycopg.AsyncConnection.connect(db_url) as holder:
                await holder.execute("SELECT 1 FROM sessions WHERE id = %s FOR NO KEY UPDATE",
                                     [s["id"]])
                post = asyncio.create_task(
                    client.post(f"/api/sessions/{s['id']}/input", json={"text": "two"}))
                seen: list[InputRow] = []
                for _ in range(400):
                    seen = _inputs(app, s["id"])
                    if len(seen) == 2:
                        break
                    await asyncio.sleep(0.005)
                assert [(x.text, x.status) for x in seen] == [("one", "done"), ("two", "pending")]
                heard = [n.payload async for n in ear.notifies(timeout=2, stop_after=1)]
                assert heard and heard[0].startswith(f"{s['id']} {seen[1].id} ")
                assert not post.done()
                await holder.rollback()
            r = await post
        assert r.status_code == 200 and acts(r.json()["events"])[0] == "you said: two"
        assert [(x.status, x.outcome) for x in _inputs(app, s["id"])] == [
            ("done", "done"), ("done", "done")]

        # An input of the session being stored elsewhere (its order lock held): this one
        # does not go ahead of it, but is stored after it, first.
        async with await psycopg.AsyncConnection.connect(db_url) as storer:
            await storer.execute("SELECT pg_advisory_xact_lock(%s, hashtext(%s))",
                                 [INPUT_ORDER_LOCK, s["id"]])
            post = asyncio.create_task(
                client.post(f"/api/sessions/{s['id']}/input", json={"text": "three"}))
            await asyncio.sleep(0.5)
            assert not post.done() and len(_inputs(app, s["id"])) == 2
            await storer.rollback()
            r = await post
        assert r.status_code == 200 and acts(r.json()["events"])[0] == "you said: three"
        assert len(_inputs(app, s["id"])) == 3
        check_log(await _log(client, s["id"]))
