"""End to end: a real server process on loopback, SIGKILL and restart, storms, streams."""

from __future__ import annotations

import asyncio
import json
import random
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from srv_helpers import AUTH, acts, check_log
from srv_jobs import LONG, TRAIN, before_search, is_running, upload, wait_job
from srv_policies import ECHO, PLANNER, slow
from srv_process import ServerProcess, descendants, wait_gone

pytestmark = pytest.mark.anyio


@pytest.fixture
def server(db_url: str, tmp_path: Path) -> Iterator[ServerProcess]:
    proc = ServerProcess(db_url, tmp_path / "server.log").start()
    try:
        yield proc
    finally:
        proc.stop()


def api(base: str) -> httpx.AsyncClient:
    return httpx.AsyncClient(base_url=base, headers=AUTH, timeout=60)


async def _policy(c: httpx.AsyncClient, doc: dict[str, Any], name: str) -> int:
    r = await c.post("/api/policies", json={"name": name, "document": doc})
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


async def _log(c: httpx.AsyncClient, sid: str) -> list[dict[str, Any]]:
    r = await c.get(f"/api/sessions/{sid}/events", params={"limit": 10000})
    assert r.status_code == 200
    events: list[dict[str, Any]] = r.json()["events"]
    return events


def _strip(e: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in e.items() if k != "delivery"}


async def test_sigkill_mid_conversations_then_restart(server: ServerProcess) -> None:
    async with api(server.url) as c:
        # Turns of ~100 ms outlive their first slice, so their inputs are stored before
        # they finish; a second talker on two sessions makes inputs arrive while a turn
        # runs (stored at once, queued). Either kind is in flight at the kill.
        pid = await _policy(c, slow(steps=4, n=20000), "slow")
        sids = [(await c.post("/api/sessions", json={"policy_id": pid})).json()["id"]
                for _ in range(6)]
        answered: dict[int, dict[str, Any]] = {}

        async def talk(sid: str, who: str) -> None:
            for i in range(20):
                r = await c.post(f"/api/sessions/{sid}/input",
                                 json={"text": f"{sid[:4]}-{who}{i}"})
                body = r.json()
                answered[body["input_id"]] = body
                await asyncio.sleep(random.uniform(0, 0.05))

        talkers = [(s, "a") for s in sids] + [(s, "b") for s in sids[:2]]
        tasks = [asyncio.create_task(talk(s, who)) for s, who in talkers]
        await asyncio.sleep(1.5)
        server.kill()
        await asyncio.gather(*tasks, return_exceptions=True)
    assert answered, "nothing was answered before the kill"

    server.start()
    async with api(server.url) as c:
        for sid in sids:  # converse on: every session continues
            r = await c.post(f"/api/sessions/{sid}/input", json={"text": "after"})
            assert r.status_code == 200 and r.json()["outcome"] == "done"
            assert acts(r.json()["events"])[-1] == "ready"
        recovered = 0
        for sid in sids:
            log = await _log(c, sid)
            outcomes = check_log(log)
            for e in log:
                if e["type"] == "recovered":
                    recovered += 1
                    assert e["input_id"] not in answered  # no client saw it before the kill
            for input_id, body in answered.items():
                mine = [_strip(e) for e in log if e.get("input_id") == input_id
                        and e["type"] in ("act", "cancelled", "error", "diagnostic", "end")]
                if input_id in outcomes:
                    assert outcomes[input_id] == body["outcome"]
                    assert mine == body["events"]
        # Inputs stored but not yet run when the server died were run on restart, logged.
        assert recovered > 0
        assert "Traceback" not in server.log.read_text()


async def test_concurrent_sessions_with_barge_in_storms(server: ServerProcess) -> None:
    async with api(server.url) as c:
        slow_pid = await _policy(c, slow(steps=4, n=10000), "slow")
        echo_pid = await _policy(c, ECHO, "echo")
        sids = [(await c.post("/api/sessions", json={"policy_id": p, "ack": k % 3 == 0})).json()["id"]
                for k, p in enumerate([slow_pid, echo_pid] * 5)]
        sent: dict[str, list[str]] = {s: [] for s in sids}
        bodies: dict[str, list[dict[str, Any]]] = {s: [] for s in sids}

        async def storm(sid: str, k: int) -> None:
            async def one(i: int) -> None:
                await asyncio.sleep(random.uniform(0, 0.3))
                text = f"{k}-{i}"
                sent[sid].append(text)
                r = await c.post(f"/api/sessions/{sid}/input", json={"text": text})
                assert r.status_code == 200, r.text
                bodies[sid].append(r.json())

            await asyncio.gather(*(one(i) for i in range(8)))

        await asyncio.gather(*(storm(s, k) for k, s in enumerate(sids)))
        interrupted = 0
        for sid in sids:
            log = await _log(c, sid)
            outcomes = check_log(log)
            assert len(outcomes) == 8  # every input accounted for, exactly once
            texts = [e["text"] for e in log if e["type"] == "input"]
            assert sorted(texts) == sorted(sent[sid])
            for body in bodies[sid]:
                assert outcomes[body["input_id"]] == body["outcome"]
                mine = [_strip(e) for e in log if e.get("input_id") == body["input_id"]
                        and e["type"] in ("act", "cancelled", "error", "diagnostic", "end")]
                assert mine == body["events"]
            interrupted += sum(1 for o in outcomes.values() if o == "interrupted")
            cancelled = [q for e in log if e["type"] == "cancelled" for q in e["seqs"]]
            assert len(cancelled) == len(set(cancelled))
        assert interrupted > 0, "the storm never barged in on a running turn"


async def test_stream_live_and_client_disconnect(server: ServerProcess) -> None:
    async with api(server.url) as c:
        pid = await _policy(c, ECHO, "echo")
        sid = (await c.post("/api/sessions", json={"policy_id": pid})).json()["id"]
        got: list[dict[str, Any]] = []

        async def read(stop_after_input: bool) -> None:
            async with c.stream("GET", f"/api/sessions/{sid}/stream",
                                params={"after": 0}) as resp:
                assert resp.headers["content-type"].startswith("text/event-stream")
                async for line in resp.aiter_lines():
                    if line.startswith("data: "):
                        got.append(json.loads(line[6:]))
                        if stop_after_input and got[-1]["type"] == "act" and \
                                got[-1]["payload"].startswith("you said"):
                            return  # disconnect mid-stream

        reader = asyncio.create_task(read(True))
        await asyncio.sleep(0.2)
        await c.post(f"/api/sessions/{sid}/input", json={"text": "live"})
        await asyncio.wait_for(reader, 10)
        assert [e["id"] for e in got] == list(range(1, len(got) + 1))
        assert got[0]["type"] == "start"
        # The session carries on after the client went away.
        r = await c.post(f"/api/sessions/{sid}/input", json={"text": "again"})
        assert acts(r.json()["events"]) == ["you said: again", "say something"]
        check_log(await _log(c, sid))


# Several processes share a session only on PostgreSQL (SQLite is for one process).
@pytest.mark.parametrize("db_url", ["postgresql"], indirect=True)
async def test_two_processes_share_one_postgres(db_url: str, tmp_path: Path) -> None:
    assert db_url.startswith("postgresql")
    a = ServerProcess(db_url, tmp_path / "a.log").start()
    b = ServerProcess(db_url, tmp_path / "b.log").start()
    try:
        async with api(a.url) as ca, api(b.url) as cb:
            pid = await _policy(ca, ECHO, "echo")
            sid = (await ca.post("/api/sessions", json={"policy_id": pid})).json()["id"]
            for i in range(6):  # alternate one conversation between the processes
                c = ca if i % 2 == 0 else cb
                r = await c.post(f"/api/sessions/{sid}/input", json={"text": f"m{i}"})
                assert acts(r.json()["events"]) == [f"you said: m{i}", "say something"]
            # Both at once: each waits behind the other's row lock, nothing is lost.
            rs = await asyncio.gather(*(
                (ca if i % 2 else cb).post(f"/api/sessions/{sid}/input", json={"text": f"c{i}"})
                for i in range(10)))
            assert all(r.status_code == 200 for r in rs), [r.text for r in rs]
            log = await _log(cb, sid)
            outcomes = check_log(log)
            assert len(outcomes) == 16
            seqs = [e["seq"] for e in log if e["type"] == "act"]
            assert seqs == list(range(1, len(seqs) + 1))
    finally:
        a.stop()
        b.stop()


async def _running_job(c: httpx.AsyncClient, server: ServerProcess, job_id: int,
                       attempt: int) -> list[int]:
    """Wait for the job's ``attempt``-th run; the server's worker processes."""
    job = await wait_job(c, job_id, lambda j: is_running(j) and j["attempts"] == attempt)
    assert job["seed"] == 7
    workers = descendants(server.pid)
    assert workers, "the job runs in a worker process"
    return workers


async def test_sigkill_retries_a_running_job_and_leaves_no_worker(server: ServerProcess) -> None:
    async with api(server.url) as c:
        set_id = await upload(c, "cake", TRAIN)
        job_id = (await c.post("/api/synthesis", json={"transcript_set_id": set_id, "seed": 7,
                                                       "options": LONG})).json()["id"]
        queued_id = (await c.post("/api/synthesis", json={"transcript_set_id": set_id,
                                                          "options": {"iterations": 5}})
                     ).json()["id"]
        workers = await _running_job(c, server, job_id, 1)
    for attempt in (2, 3):
        server.kill()
        # The orphaned workers see their server gone and exit by themselves, at once (0.1 s,
        # given a loaded machine's latitude).
        assert wait_gone(workers, 5.0) == []
        server.start()
        async with api(server.url) as c:
            job = (await c.get(f"/api/synthesis/{job_id}")).json()
            assert job["status"] in ("queued", "running") and job["result"] is None, job
            workers = await _running_job(c, server, job_id, attempt)
            waiting = (await c.get(f"/api/synthesis/{queued_id}")).json()
            assert waiting["status"] == "queued" and waiting["attempts"] == 0, waiting
    server.kill()
    assert wait_gone(workers, 5.0) == []
    server.start()
    async with api(server.url) as c:
        job = (await c.get(f"/api/synthesis/{job_id}")).json()
        assert job["status"] == "failed" and job["attempts"] == 3, job
        assert "3 attempts" in job["message"] and "server stopped" in job["message"]
        # The job queued behind it survived every restart, and runs now.
        done = await wait_job(c, queued_id, lambda j: j["status"] in ("done", "failed"))
        assert done["status"] == "done" and done["attempts"] == 1, done
        assert [p["id"] for p in (await c.get("/api/policies")).json()] == [
            done["result"]["policy_id"]]


async def test_sigkill_while_a_large_set_is_read_leaves_no_worker(db_url: str, tmp_path: Path
                                                                  ) -> None:
    # Reading and preparing 18 000 turns takes seconds, long before the search looks at its
    # stop flag: the worker must still go with its server.
    server = ServerProcess(db_url, tmp_path / "server.log", DMPL_MAX_TRANSCRIPT_TURNS="100000",
                           DMPL_MAX_BODY_BYTES="20000000",
                           DMPL_MAX_TRANSCRIPT_BYTES="20000000").start()
    try:
        turns = [{"speaker": "system" if i % 2 else "user", "intent": f"i{i % 7}",
                  "text": f"t {i}"} for i in range(6000)]
        async with api(server.url) as c:
            r = await c.post("/api/transcripts", json={
                "name": "big", "transcripts": [{"id": f"t{k}", "turns": turns} for k in range(3)]})
            assert r.status_code == 201, r.text
            job_id = (await c.post("/api/synthesis", json={
                "transcript_set_id": r.json()["id"], "options": LONG})).json()["id"]
            await wait_job(c, job_id, before_search)
            workers = descendants(server.pid)
        server.kill()
        assert wait_gone(workers, 5.0) == []
    finally:
        server.stop()


# Another live server takes over the jobs of a lost one only on PostgreSQL.
@pytest.mark.parametrize("db_url", ["postgresql"], indirect=True)
async def test_a_live_server_takes_over_the_jobs_of_a_lost_one(db_url: str, tmp_path: Path
                                                                ) -> None:
    a = ServerProcess(db_url, tmp_path / "a.log").start()
    b = ServerProcess(db_url, tmp_path / "b.log").start()
    try:
        async with api(a.url) as ca, api(b.url) as cb:
            set_id = await upload(ca, "cake", TRAIN)
            job_id = (await ca.post("/api/synthesis", json={
                "transcript_set_id": set_id, "seed": 7, "options": LONG})).json()["id"]
            workers = await _running_job(ca, a, job_id, 1)
            assert descendants(b.pid) == []
            a.kill()
            assert wait_gone(workers, 5.0) == []
            await _running_job(cb, b, job_id, 2)  # b noticed within its reclaim period
            assert (await cb.delete(f"/api/synthesis/{job_id}")).status_code == 202
            job = await wait_job(cb, job_id, lambda j: j["status"] == "cancelled", timeout=10)
            assert job["attempts"] == 2
    finally:
        a.stop()
        b.stop()


async def test_draft_session_streams_its_plans_across_a_restart(server: ServerProcess) -> None:
    async with api(server.url) as c:
        s = (await c.post("/api/sessions", json={"document": PLANNER, "seed": 0})).json()
        await c.post(f"/api/sessions/{s['id']}/input", json={"text": "yo"})
    server.kill()
    server.start()
    async with api(server.url) as c:
        r = (await c.post(f"/api/sessions/{s['id']}/input", json={"text": "help"})).json()
        assert acts(r["events"]) == ["help!", "hi"]
        got: list[dict[str, Any]] = []
        async with c.stream("GET", f"/api/sessions/{s['id']}/stream",
                            params={"after": 0}) as resp:
            async for line in resp.aiter_lines():
                if line.startswith("data: "):
                    got.append(json.loads(line[6:]))
                    if got[-1]["type"] == "turn" and got[-1].get("input_id") == r["input_id"]:
                        break
        types = [e["type"] for e in got]
        assert types.count("plan") == 3 and "replan" in types and "warning" in types
        check_log(got)
