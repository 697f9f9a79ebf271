"""Barge-in and live streams across server processes on one PostgreSQL
(LISTEN/NOTIFY), and the listener that carries them."""

from __future__ import annotations

import asyncio
import json
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

import httpx
import psycopg
import pytest
from srv_helpers import AUTH, acts, check_log, make_policy, make_session
from srv_policies import ECHO, slow
from srv_process import ServerProcess

from server.runtime.notify import CHANNEL, LOG_CHANNEL, ORIGIN, InputListener

pytestmark = [pytest.mark.anyio, pytest.mark.parametrize("db_url", ["postgresql"], indirect=True)]


def api(base: str) -> httpx.AsyncClient:
    return httpx.AsyncClient(base_url=base, headers=AUTH, timeout=120)


async def until(check: Callable[[], Awaitable[bool]], what: str, timeout: float = 60) -> None:
    """Poll ``check`` until it holds (the timeout is only a safety net)."""
    try:
        async with asyncio.timeout(timeout):
            while not await check():
                await asyncio.sleep(0.02)
    except TimeoutError:
        pytest.fail(what)


async def row_locked(db_url: str, sid: str) -> bool:
    """Whether a turn holds the session's row lock (in some process)."""
    async with await psycopg.AsyncConnection.connect(db_url) as conn:
        try:
            await conn.execute("SELECT 1 FROM sessions WHERE id = %s FOR NO KEY UPDATE NOWAIT",
                               [sid])
        except psycopg.errors.LockNotAvailable:
            return True
        return False


async def input_stored(db_url: str, sid: str, text: str) -> bool:
    """Whether the session's input ``text`` is committed. An idle session's turn stores it
    when its first slice ran out (``_turn``), so by then that slice has acted."""
    async with await psycopg.AsyncConnection.connect(db_url) as conn:
        cur = await conn.execute("SELECT 1 FROM session_inputs WHERE session_id = %s "
                                 "AND text = %s", [sid, text])
        return await cur.fetchone() is not None


async def test_an_input_at_another_process_barges_in(db_url: str, tmp_path: Path) -> None:
    a = ServerProcess(db_url, tmp_path / "a.log").start()
    b = ServerProcess(db_url, tmp_path / "b.log").start()
    try:
        async with api(a.url) as ca, api(b.url) as cb:
            # One input runs 400 heavy statements: seconds, far longer than a barge-in takes.
            r = await ca.post("/api/policies", json={"name": "slow",
                                                     "document": slow(steps=400, n=20000)})
            sid = (await ca.post("/api/sessions", json={"policy_id": r.json()["id"]})).json()["id"]
            long = asyncio.create_task(ca.post(f"/api/sessions/{sid}/input",
                                               json={"text": "long"}))
            await until(lambda: row_locked(db_url, sid), "A's turn never took the row lock")
            # the row is locked from the turn's first round trip, before it acts: barging in
            # then would leave nothing to cancel
            await until(lambda: input_stored(db_url, sid, "long"), "A's input was never stored")
            rb = await cb.post(f"/api/sessions/{sid}/input", json={"text": "barge"})
            ra = await long
            assert ra.status_code == 200 and rb.status_code == 200, (ra.text, rb.text)
            first, second = ra.json(), rb.json()

            # A's turn stopped early (its "done" act never came), B's input ran next.
            assert first["outcome"] == "interrupted", first
            assert acts(first["events"]) == ["working"]
            assert second["outcome"] == "done" and second["input_id"] > first["input_id"]
            working = [e["seq"] for e in first["events"] if e["type"] == "act"]
            cancelled = [e for e in second["events"] if e["type"] == "cancelled"]
            assert [e["seqs"] for e in cancelled] == [working]

            log = (await cb.get(f"/api/sessions/{sid}/events",
                                params={"limit": 10000})).json()["events"]
            assert check_log(log) == {first["input_id"]: "interrupted",
                                      second["input_id"]: "done"}
            assert [e["text"] for e in log if e["type"] == "input"] == ["long", "barge"]
            delivery = {e["seq"]: e["delivery"] for e in log if e["type"] == "act"}
            assert delivery[working[0]] == "cancelled"
    finally:
        a.stop()
        b.stop()
    for proc in (a, b):
        assert "Traceback" not in proc.log.read_text()


async def test_listener_reconnects_and_ignores_its_own_process(db_url: str) -> None:
    heard: list[tuple[str, int]] = []
    logs: list[tuple[str, int]] = []
    listens: list[int] = []
    listener = InputListener(db_url, lambda sid, iid: heard.append((sid, iid)),
                             on_log=lambda sid, last: logs.append((sid, last)),
                             on_listen=lambda: listens.append(listener.connections),
                             backoff_s=0.05)
    listener.start()
    try:
        await asyncio.wait_for(listener.listening.wait(), 30)
        first = listener.backend_pid
        async with await psycopg.AsyncConnection.connect(db_url, autocommit=True) as conn:
            await conn.execute("SELECT pg_terminate_backend(%s)", [first])

            async def relistening() -> bool:
                return listener.connections == 2 and listener.listening.is_set()

            await until(relistening, "the listener did not reconnect")
            assert listener.backend_pid != first
            for payload in (f"s1 7 {ORIGIN}", "not a payload", "s1 8 elsewhere"):
                await conn.execute("SELECT pg_notify(%s, %s)", [CHANNEL, payload])
            for payload in (f"s1 30 {ORIGIN}", "s1 31 elsewhere"):
                await conn.execute("SELECT pg_notify(%s, %s)", [LOG_CHANNEL, payload])

            async def heard_both() -> bool:
                return bool(heard) and bool(logs)

            await until(heard_both, "no notification arrived after the reconnect")
        # In order on one connection: its own and the malformed one came first, unheard.
        assert heard == [("s1", 8)]
        assert logs == [("s1", 31)]
        # Each (re)start of listening says so (the runtime then catches its streams up).
        assert listens == [1, 2]
    finally:
        await listener.stop()


def _published(entry: dict[str, Any]) -> dict[str, Any]:
    """An entry as the stream and the log both carry it (the log adds delivery states)."""
    return {k: v for k, v in entry.items() if k != "delivery"}


async def test_a_stream_shows_turns_run_by_another_process(db_url: str, tmp_path: Path) -> None:
    a = ServerProcess(db_url, tmp_path / "a.log").start()
    b = ServerProcess(db_url, tmp_path / "b.log").start()
    try:
        async with api(a.url) as ca, api(b.url) as cb:
            pid = await make_policy(ca, ECHO)
            sid = (await make_session(ca, pid, ack=True))["id"]
            got: list[dict[str, Any]] = []
            closed = asyncio.Event()

            async def read() -> None:  # the stream at B, from the start of the log
                async with cb.stream("GET", f"/api/sessions/{sid}/stream",
                                     params={"after": 0}) as resp:
                    async for line in resp.aiter_lines():
                        if line.startswith("data: ") and line != "data: {}":
                            got.append(json.loads(line[6:]))
                        elif line == "event: closed":
                            closed.set()
                            return

            reader = asyncio.create_task(read())

            async def has_backlog() -> bool:
                return bool(got)

            await until(has_backlog, "the stream sent nothing")

            async def say(c: httpx.AsyncClient, text: str) -> None:
                r = await c.post(f"/api/sessions/{sid}/input", json={"text": text})
                assert r.status_code == 200, r.text

            for i in range(6):  # mostly at A, now and then at B, some at once
                await say(ca, f"a{i}")
                if i % 3 == 2:
                    await say(cb, f"b{i}")
            await asyncio.gather(*(say(ca if i % 2 else cb, f"both{i}") for i in range(6)))
            seq = max(e["seq"] for e in got if e["type"] == "act")
            r = await ca.post(f"/api/sessions/{sid}/ack", json={"seq": seq})
            assert r.status_code == 200, r.text
            await say(ca, "last")  # the log ends with a turn B did not run

            log = (await ca.get(f"/api/sessions/{sid}/events",
                                params={"limit": 10000})).json()["events"]
            check_log(log)

            async def caught_up() -> bool:
                return bool(got) and got[-1]["id"] >= log[-1]["id"]

            await until(caught_up, "the stream at B never showed A's last turn")
            # Exactly the log: same ids in the same order, no gap, no duplicate, same entries.
            assert [e["id"] for e in got] == [e["id"] for e in log]
            assert [_published(e) for e in got] == [_published(e) for e in log]
            assert {"a5", "last", "b2"} <= {e["text"] for e in got if e["type"] == "input"}

            # Deleted at A: the stream at B ends.
            assert (await ca.delete(f"/api/sessions/{sid}")).status_code == 204
            await until(lambda: _is_set(closed), "the stream at B did not end on deletion")
            await asyncio.wait_for(reader, 60)
    finally:
        a.stop()
        b.stop()
    for proc in (a, b):
        assert "Traceback" not in proc.log.read_text()


async def _is_set(event: asyncio.Event) -> bool:
    return event.is_set()
