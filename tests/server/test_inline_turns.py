"""Short turns on the event loop (SQLite): same results as in the pool, and never a
wait there — a long turn or a busy write lock hands the rest to the pool."""

from __future__ import annotations

import asyncio
import sqlite3
import threading
from pathlib import Path
from typing import Any

import pytest
from conftest import Running
from srv_helpers import acts, check_log, make_policy, make_session
from srv_policies import ECHO, PLANNER, slow

from server.db.inline import CHECKPOINT_EVERY

pytestmark = pytest.mark.anyio

SAYINGS = ["hello", "help", "again", "bye"]


def _shape(log: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
    """A log without what differs between two runs (ids of sessions, time)."""
    return [(e["type"], e.get("payload"), e.get("seq"), e.get("status"), e.get("outcome"),
             e.get("text")) for e in log]


async def _conversation(running: Running, document: dict[str, Any],
                        **settings: Any) -> list[tuple[Any, ...]]:
    async with running(**settings) as (_app, client):
        name = f"{document['name']} {settings}"  # one database serves both runs
        s = await make_session(client, await make_policy(client, document, name=name))
        for text in SAYINGS:
            r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": text})
            assert r.status_code == 200, r.text
        log = (await client.get(f"/api/sessions/{s['id']}/events")).json()["events"]
        check_log(log)
        return _shape(log)


@pytest.mark.parametrize("document", [ECHO, PLANNER], ids=["echo", "planner"])
async def test_inline_and_pooled_turns_write_the_same_log(
    running: Running, document: dict[str, Any],
) -> None:
    pooled = await _conversation(running, document, inline_turn_ms=0)
    inline = await _conversation(running, document)
    assert inline == pooled
    assert len(pooled) > 4 * len(SAYINGS)


async def test_a_turn_past_the_inline_budget_goes_on_in_the_pool(running: Running) -> None:
    async with running(inline_turn_ms=0.5, slice_ms=5) as (_app, client):
        s = await make_session(client, await make_policy(client, slow(steps=6, n=20000)))
        r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "go"})
        assert r.status_code == 200 and acts(r.json()["events"]) == ["working", "done",
                                                                     "ready"]
        check_log((await client.get(f"/api/sessions/{s['id']}/events")).json()["events"])


@pytest.mark.parametrize("db_url", ["sqlite"], indirect=True)  # (PostgreSQL: all in the pool)
async def test_a_busy_write_lock_never_holds_up_the_event_loop(
    running: Running, db_url: str,
) -> None:
    """Another process holds SQLite's write lock: inputs and starts wait in the pool
    while the loop goes on answering; they complete once the lock is free."""
    path = Path(db_url.removeprefix("sqlite:///"))
    async with running() as (_app, client):
        pid = await make_policy(client, ECHO)
        s = await make_session(client, pid)
        holding, release = threading.Event(), threading.Event()

        def other_process() -> None:
            conn = sqlite3.connect(path, isolation_level=None)
            conn.execute("BEGIN IMMEDIATE")
            holding.set()
            release.wait(30)
            conn.execute("ROLLBACK")
            conn.close()

        holder = threading.Thread(target=other_process)
        holder.start()
        assert await asyncio.to_thread(holding.wait, 10)
        try:
            turn = asyncio.create_task(
                client.post(f"/api/sessions/{s['id']}/input", json={"text": "x"}))
            start = asyncio.create_task(
                client.post("/api/sessions", json={"policy_id": pid, "seed": 1}))
            await asyncio.sleep(0.2)  # both reach the lock, and wait for it in the pool
            r = await client.get(f"/api/sessions/{s['id']}")
            assert r.status_code == 200 and not turn.done() and not start.done()
        finally:
            release.set()
            await asyncio.to_thread(holder.join, 30)
        r = await turn
        assert r.status_code == 200 and acts(r.json()["events"]) == ["you said: x",
                                                                     "say something"]
        assert (await start).status_code == 201
        check_log((await client.get(f"/api/sessions/{s['id']}/events")).json()["events"])


@pytest.mark.parametrize("db_url", ["sqlite"], indirect=True)
async def test_the_log_is_checkpointed_off_the_loop(running: Running) -> None:
    """Inline commits never checkpoint SQLite's log themselves; the runtime does, in the
    pool, every ``CHECKPOINT_EVERY`` of them."""
    async with running() as (app, client):
        db = app.state.services.db
        calls: list[tuple[int, int, int]] = []
        real = db.checkpoint

        def counted() -> tuple[int, int, int]:
            result = real()
            calls.append(result)
            return result

        db.checkpoint = counted
        s = await make_session(client, await make_policy(client, ECHO))
        inline = db.inline()
        assert inline is not None
        for k in range(CHECKPOINT_EVERY + 10):
            r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": f"{k}"})
            assert r.status_code == 200
        for _ in range(100):
            if calls:
                break
            await asyncio.sleep(0.02)
        assert len(calls) == 1
        busy, frames, copied = calls[0]
        assert busy == 0 and frames > 0 and copied == frames  # the whole log, at once
        assert inline.commits < CHECKPOINT_EVERY


@pytest.mark.parametrize("db_url", ["sqlite"], indirect=True)
async def test_a_full_disk_on_the_loops_connection_is_a_503_and_keeps_nothing(
    running: Running,
) -> None:
    """The event loop's own connection raises ``sqlite3``'s errors, not SQLAlchemy's:
    a turn that cannot be written is answered as the database being unavailable."""
    async with running() as (app, client):
        s = await make_session(client, await make_policy(client, ECHO))
        inline = app.state.services.db.inline()
        assert inline is not None
        pages = inline.cursor().execute("PRAGMA page_count").fetchone()[0]
        inline.cursor().execute(f"PRAGMA max_page_count = {pages}")  # no room to grow
        r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "x" * 9000})
        assert r.status_code == 503, r.text
        assert r.json()["errors"][0]["code"] == "unavailable"
        inline.cursor().execute("PRAGMA max_page_count = 1073741823")
        r = await client.post(f"/api/sessions/{s['id']}/input", json={"text": "again"})
        assert r.status_code == 200 and acts(r.json()["events"]) == ["you said: again",
                                                                     "say something"]
        log = (await client.get(f"/api/sessions/{s['id']}/events")).json()["events"]
        assert [e["text"] for e in log if e["type"] == "input"] == ["again"]
        check_log(log)
