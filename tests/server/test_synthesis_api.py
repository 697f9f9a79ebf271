"""Transcript uploads and synthesis jobs (worker processes), with their bad inputs."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path
from typing import Any

import httpx
import pytest
from srv_jobs import LONG, READ_SHARE, TEST, TRAIN, before_search, is_running, upload, wait_job
from srv_process import descendants

from dmpl_core.synthesis import load_transcripts, synthesize
from dmpl_core.synthesis.emit import rules_of
from server.db.engine import Database
from server.jobs._worker import _Job, options_for, scores

pytestmark = pytest.mark.anyio
FINAL = ("done", "failed", "cancelled", "interrupted")


async def test_upload_is_all_or_nothing_with_located_errors(client: httpx.AsyncClient) -> None:
    sid = await upload(client, "cake", TRAIN)
    got = (await client.get(f"/api/transcripts/{sid}")).json()
    assert got["count"] == 5 and got["transcripts"][0]["id"] == "cake-01"
    bad_tsv = b"agent\tintent\tutterance\nsystem\thi\tHello\nrobot\tx\ty\n"
    files = [("files", ("good.tsv", TRAIN[0].read_bytes())), ("files", ("bad.tsv", bad_tsv)),
             ("files", ("bad.json", b'{"id": "j", "turns": [{"speaker": "user"'))]
    r = await client.post("/api/transcripts", data={"name": "mixed"}, files=files)
    assert r.status_code == 422
    errors = r.json()["errors"]
    assert {e["file"] for e in errors} == {"bad.tsv", "bad.json"}
    assert any(e["file"] == "bad.tsv" and e["line"] == 3 for e in errors)
    names = [s["name"] for s in (await client.get("/api/transcripts")).json()]
    assert names == ["cake"]  # nothing of the failed upload was stored
    dup = [("files", ("a.tsv", TRAIN[0].read_bytes())), ("files", ("a.tsv", TRAIN[0].read_bytes()))]
    r = await client.post("/api/transcripts", files=dup)
    assert r.status_code == 422 and "duplicate" in r.json()["errors"][0]["message"]
    r = await client.post("/api/transcripts", data={"name": "none"})
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/files"
    r = await client.post("/api/transcripts", data={"name": "cake"},
                          files=[("files", ("x.tsv", TRAIN[1].read_bytes()))])
    assert r.status_code == 409
    r = await client.post("/api/transcripts", json={"name": "j", "transcripts": [
        {"id": "t1", "turns": [{"speaker": "system", "intent": "hello", "text": "Hi"}]}]})
    assert r.status_code == 201 and r.json()["count"] == 1


async def test_real_job_on_the_cake_vendor(client: httpx.AsyncClient) -> None:
    train_id = await upload(client, "cake vendor", TRAIN)
    test_id = await upload(client, "cake vendor test", TEST)
    options = {"iterations": 300}
    r = await client.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                  "test_set_id": test_id, "seed": 4,
                                                  "options": options})
    assert r.status_code == 202, r.text
    job_id = r.json()["id"]
    assert r.json()["status"] in ("queued", "running")
    seen: list[dict[str, Any]] = []
    async with client.stream("GET", f"/api/synthesis/{job_id}/stream") as resp:
        async for line in resp.aiter_lines():
            if line.startswith("data: "):
                seen.append(json.loads(line[6:]))
    job = seen[-1]
    assert job["status"] == "done", job
    progress = [j["progress"] for j in seen]
    assert progress == sorted(progress) and progress[-1] == 1.0
    assert job["best_costs"] and job["best_costs"] == sorted(job["best_costs"], reverse=True)
    result = job["result"]
    # The same computation here gives the same policy and the same scores.
    train, test = load_transcripts(TRAIN), load_transcripts(TEST)
    found = synthesize(train, seed=4, options=options_for(options))
    rows, _ = scores(train, test, found.document, 4)
    assert result["scores"] == rows
    assert [s["name"] for s in rows] == ["next-action accuracy", "free-run alignment"]
    assert result["report"]["evaluation"]["on"] == "test set"
    policy = (await client.get(f"/api/policies/{result['policy_id']}")).json()
    assert policy["name"] == "cake vendor" and policy["version"] == result["version"] == 1
    assert policy["document"] == found.document
    versions = (await client.get(f"/api/policies/{result['policy_id']}/versions")).json()
    assert versions[0]["message"] == f"synthesized by job {job_id}"
    s = await client.post("/api/sessions", json={"policy_id": result["policy_id"], "seed": 0})
    assert s.status_code == 201
    # A second job on the same set: its policy gets a name of its own.
    r = await client.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                  "options": {"iterations": 20}})
    again = await wait_job(client, r.json()["id"], lambda j: j["status"] in FINAL)
    assert again["status"] == "done"
    assert again["result"]["report"]["evaluation"]["on"] == "training set"
    second = (await client.get(f"/api/policies/{again['result']['policy_id']}")).json()
    assert second["name"] == f"cake vendor (job {again['id']})"


async def test_cancel_a_running_job(client: httpx.AsyncClient) -> None:
    train_id = await upload(client, "cake", TRAIN)
    r = await client.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                  "options": LONG})
    job_id = r.json()["id"]
    await wait_job(client, job_id, is_running)
    r = await client.delete(f"/api/synthesis/{job_id}")
    assert r.status_code == 202
    job = await wait_job(client, job_id, lambda j: j["status"] in FINAL, timeout=10)
    assert job["status"] == "cancelled" and job["result"] is None
    assert (await client.get("/api/policies")).json() == []
    assert (await client.delete(f"/api/synthesis/{job_id}")).status_code == 409


async def test_jobs_survive_a_graceful_restart(running: Any) -> None:
    async with running() as (_app, c):
        train_id = await upload(c, "cake", TRAIN)
        job_id = (await c.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                       "seed": 5, "options": LONG})).json()["id"]
        queued_id = (await c.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                          "options": {"iterations": 5}})
                     ).json()["id"]
        await wait_job(c, job_id, is_running)
    async with running() as (_app, c):
        # The running job starts again (a stop is not a failed attempt); the queued one waits.
        job = await wait_job(c, job_id, is_running)
        assert job["attempts"] == 1 and job["seed"] == 5 and job["result"] is None
        assert (await c.get(f"/api/synthesis/{queued_id}")).json()["status"] == "queued"
        assert (await c.delete(f"/api/synthesis/{job_id}")).status_code == 202
        await wait_job(c, job_id, lambda j: j["status"] == "cancelled", timeout=10)
        done = await wait_job(c, queued_id, lambda j: j["status"] in FINAL)
        assert done["status"] == "done", done


async def test_a_stopped_servers_worker_cannot_claim_its_queued_job(running: Any,
                                                                      db_url: str) -> None:
    # The pool may have handed the queued job to a worker before the stop; that worker,
    # still finishing, must not start it under the stopped server's name.
    async with running() as (app, c):
        train_id = await upload(c, "cake", TRAIN)
        job_id = (await c.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                       "options": LONG})).json()["id"]
        queued_id = (await c.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                          "options": {"iterations": 5}})
                     ).json()["id"]
        await wait_job(c, job_id, is_running)
        owner = app.state.services.jobs.owner
    db = Database(db_url)
    try:
        assert _Job(db, queued_id, os.getppid(), owner).run() == "taken over"
    finally:
        db.dispose()
    async with running() as (_app, c):
        queued = (await c.get(f"/api/synthesis/{queued_id}")).json()
        assert queued["status"] in ("queued", "running") and queued["attempts"] <= 1
        assert (await c.delete(f"/api/synthesis/{job_id}")).status_code == 202
        done = await wait_job(c, queued_id, lambda j: j["status"] in FINAL)
        assert done["status"] == "done" and done["attempts"] == 1, done


async def test_a_dead_worker_is_retried_then_the_job_fails_with_the_reason(running: Any) -> None:
    async with running(synthesis_max_attempts=2) as (_app, c):
        train_id = await upload(c, "cake", TRAIN)
        job_id = (await c.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                       "seed": 5, "options": LONG})).json()["id"]
        for attempt in (1, 2):
            await wait_job(c, job_id, lambda j, n=attempt: is_running(j) and j["attempts"] == n)
            workers = _workers()
            assert workers
            for pid in workers:
                os.kill(pid, signal.SIGKILL)
        job = await wait_job(c, job_id, lambda j: j["status"] in FINAL, timeout=30)
        assert job["status"] == "failed" and job["attempts"] == 2, job
        assert "2 attempts" in job["message"] and "worker process died" in job["message"]
        # The pool is replaced: the next job runs.
        r = await c.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                 "options": {"iterations": 5}})
        done = await wait_job(c, r.json()["id"], lambda j: j["status"] in FINAL)
        assert done["status"] == "done", done


def _workers() -> list[int]:
    """This test process's synthesis worker processes (spawned by multiprocessing)."""
    out = []
    for pid in descendants(os.getpid()):
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if b"spawn_main" in cmd:
            out.append(pid)
    return out


async def test_cancel_is_honoured_while_the_transcripts_are_read(running: Any) -> None:
    # A set large enough that reading and preparing it takes seconds: the cancel must not
    # wait for the search to begin.
    turns = [{"speaker": "system" if i % 2 else "user", "intent": f"i{i % 7}", "text": f"t {i}"}
             for i in range(6000)]
    big = [{"id": f"t{k}", "turns": turns} for k in range(3)]
    async with running(max_transcript_turns=100_000, max_body_bytes=20_000_000,
                       max_transcript_bytes=20_000_000) as (_app, c):
        r = await c.post("/api/transcripts", json={"name": "big", "transcripts": big})
        assert r.status_code == 201, r.text
        job_id = (await c.post("/api/synthesis", json={"transcript_set_id": r.json()["id"],
                                                       "options": LONG})).json()["id"]
        await wait_job(c, job_id, before_search)
        asked = time.monotonic()
        assert (await c.delete(f"/api/synthesis/{job_id}")).status_code == 202
        job = await wait_job(c, job_id, lambda j: j["status"] in FINAL, timeout=10)
        assert job["status"] == "cancelled" and job["progress"] <= READ_SHARE, job
        took = time.monotonic() - asked
        assert took < 5, took


async def test_upload_caps(running: Any) -> None:
    async with running(max_transcript_bytes=3_000, max_transcript_turns=30) as (_app, c):
        big = [("files", ("big.tsv", b"agent\tintent\tutterance\n" + b"user\t\thello\n" * 400))]
        r = await c.post("/api/transcripts", data={"name": "big"}, files=big)
        assert r.status_code == 413 and r.json()["errors"][0]["code"] == "too_large"
        assert "max_transcript_bytes" in r.json()["errors"][0]["message"]
        many = {"name": "many", "transcripts": [
            {"id": f"t{k}", "turns": [{"speaker": "system", "intent": "hi", "text": "Hi"}] * 8}
            for k in range(5)]}
        r = await c.post("/api/transcripts", json=many)
        assert r.status_code == 422 and r.json()["errors"][0]["code"] == "too_many_turns"
        assert "t3" in r.json()["errors"][0]["message"]
        deep: Any = "x"
        for _ in range(150):
            deep = {"d": deep}
        r = await c.post("/api/transcripts", json={"name": "deep", "transcripts": [
            {"id": "d", "meta": {"m": deep}, "turns": [{"speaker": "system", "intent": "hi",
                                                         "text": "Hi"}]}]})
        assert r.status_code == 422, r.text
        assert r.json()["errors"][0]["pointer"].startswith("/transcripts/0/meta/m/d/d")
        assert (await c.get("/api/transcripts")).json() == []


async def test_bad_synthesis_requests(client: httpx.AsyncClient) -> None:
    r = await client.post("/api/synthesis", json={"transcript_set_id": 99})
    assert r.status_code == 404 and r.json()["errors"][0]["pointer"] == "/transcript_set_id"
    train_id = await upload(client, "cake", TRAIN[:1])
    r = await client.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                  "test_set_id": 98})
    assert r.status_code == 404 and r.json()["errors"][0]["pointer"] == "/test_set_id"
    users = await client.post("/api/transcripts", json={"name": "users", "transcripts": [
        {"id": "u", "turns": [{"speaker": "user", "intent": None, "text": "hello?"}]}]})
    r = await client.post("/api/synthesis", json={"transcript_set_id": users.json()["id"]})
    assert r.status_code == 422 and r.json()["errors"][0]["code"] == "empty_set"
    for options, pointer in (({"iterations": 0}, "/options/iterations"),
                             ({"colour": 1}, "/options/colour")):
        r = await client.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                      "options": options})
        assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == pointer
    assert (await client.get("/api/synthesis/77")).status_code == 404
    assert (await client.delete("/api/synthesis/77")).status_code == 404
    assert (await client.get("/api/synthesis/77/stream")).status_code == 404
    assert (await client.get("/api/synthesis")).json() == []


GREET = {"note": "[locked] greet", "if": ["!", "greeted"],
         "@do": [{"@act": {"`intent`": "`greeting.hello`", "`text`": "`Hello!`"}},
                 {"@set": "`greeted`", "val": True}]}


def _base(greet: dict[str, Any]) -> dict[str, Any]:
    return {"dmpl": "1.0", "fluents": {"greeted": False}, "main": {"@fork": [greet]}}


async def test_job_from_a_base_keeps_its_locks(client: httpx.AsyncClient) -> None:
    train_id = await upload(client, "cake", TRAIN)
    r = await client.post("/api/policies", json={"name": "human", "document": _base(GREET)})
    assert r.status_code == 201, r.text
    pid = r.json()["id"]
    # version 2 has no lock: the job must use the version it was given
    r = await client.put(f"/api/policies/{pid}", json={"document": _base({**GREET, "note": "greet"})})
    assert r.status_code in (200, 201), r.text
    options = {"iterations": 100, "chains": 1}
    r = await client.post("/api/synthesis", json={"transcript_set_id": train_id, "seed": 1,
                                                  "options": options,
                                                  "base": {"policy_id": pid, "version": 1}})
    assert r.status_code == 202, r.text
    job = await wait_job(client, r.json()["id"], lambda j: j["status"] in FINAL)
    assert job["status"] == "done", job
    doc = (await client.get(f"/api/policies/{job['result']['policy_id']}")).json()["document"]
    train = load_transcripts(TRAIN)
    found = synthesize(train, seed=1, options=options_for(options), base=_base(GREET))
    assert doc == found.document
    first = rules_of(doc)[0]
    assert first["note"] == "[locked] kept from the base: /main/@fork/0"
    assert first["@do"][-1] == GREET  # the created policy keeps the lock
    assert job["result"]["report"]["locked"] == ["/main/@fork/0"]


async def test_bad_base_requests(client: httpx.AsyncClient) -> None:
    train_id = await upload(client, "cake", TRAIN[:2])
    bad = _base({**GREET, "note": "[Locked] greet"})
    pid = (await client.post("/api/policies", json={"name": "h", "document": bad})).json()["id"]
    for base, status, pointer in (
            ({"policy_id": 999}, 404, "/base/policy_id"),
            ({"policy_id": pid, "version": 7}, 404, "/base/version"),
            ({"policy_id": pid, "version": 0}, 422, "/base/version"),
            ({"policy": pid}, 422, "/base/policy_id"),
            ("human", 422, "/base"),
            ({"policy_id": pid}, 422, "/base/document/main/@fork/0/note")):
        r = await client.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                      "base": base})
        assert r.status_code == status, (base, r.text)
        assert r.json()["errors"][0]["pointer"] == pointer, (base, r.json())
    r = await client.post("/api/synthesis", json={"transcript_set_id": train_id,
                                                  "base": {"policy_id": pid}})
    assert r.json()["errors"][0]["suggestion"] == 'write the note as "[locked] greet"'
    assert (await client.get("/api/synthesis")).json() == []
