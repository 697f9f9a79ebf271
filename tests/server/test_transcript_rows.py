"""Transcript sets at the scale of a log: uploads streamed into a row per transcript, all or
nothing, and a job that reads them back in pages."""

from __future__ import annotations

import json
import os
from typing import Any

import httpx
import pytest
from conftest import Running
from sqlalchemy import func, select
from srv_jobs import CAKE

from dmpl_core.errors import DmplError
from server.db import transcripts as stored_rows
from server.db.engine import Database
from server.db.models import JOBS, TRANSCRIPTS, SynthesisJob
from server.jobs._worker import READ_SHARE, _Job, _StoredSet
from server.limits import upload_limit

pytestmark = pytest.mark.anyio
TURNS = 10


def _transcript(k: int) -> dict[str, Any]:
    text = "mots ça « ok » " * 10
    turns = [{"speaker": "user", "intent": None, "text": f"turn {i} of log {k}: {text}"}
             if i % 2 == 0 else {"speaker": "system", "intent": f"act.{i % 3}", "text": "ok"}
             for i in range(TURNS)]
    return {"id": f"log-{k}", "meta": {"n": k}, "turns": turns}


def _jsonl(first: int, n: int) -> bytes:
    return "".join(json.dumps(_transcript(k)) + "\n" for k in range(first, first + n)).encode()


def _count_rows(db_url: str) -> int:
    db = Database(db_url)
    try:
        with db.read() as s:
            return int(s.execute(select(func.count()).select_from(TRANSCRIPTS)).scalar_one())
    finally:
        db.dispose()


async def _upload(c: httpx.AsyncClient, name: str, files: list[tuple[str, bytes]]
                  ) -> httpx.Response:
    return await c.post("/api/transcripts", data={"name": name},
                        files=[("files", (n, data)) for n, data in files])


LARGE = {"max_transcript_bytes": 6_000_000, "max_transcript_turns": 100_000}


async def test_a_large_upload_of_files_and_json_lines_is_stored_as_rows(
        running: Running, db_url: str) -> None:
    logs = [(f"part-{i}.jsonl", _jsonl(600 * i, 600)) for i in range(3)]
    cake = [(p.name, p.read_bytes()) for p in sorted(CAKE.glob("cake-0[1-3].tsv"))]
    files = [logs[0], *cake, logs[1], logs[2]]
    size = sum(len(d) for _, d in files)
    # Past the general body limit (2 MB): a multipart upload has a limit of its own.
    assert size > 2_000_000 and upload_limit(LARGE["max_transcript_bytes"]) > size
    async with running(**LARGE) as (_app, c):
        r = await _upload(c, "a year of logs", files)
        assert r.status_code == 201, r.text
        made = r.json()
        cake_turns = sum(len(d.decode().strip().splitlines()) - 1 for _, d in cake)
        assert (made["count"], made["turns"]) == (1803, 1800 * TURNS + cake_turns)
        assert _count_rows(db_url) == 1803
        got = await c.get(f"/api/transcripts/{made['id']}")
        # Streamed a page of rows at a time, and still one JSON document of the model.
        assert got.status_code == 200 and got.headers["content-type"] == "application/json"
        one = got.json()
        assert {k: v for k, v in one.items() if k != "transcripts"} == made
        ids = [t["id"] for t in one["transcripts"]]
        # The upload's order: files as sent, a JSON Lines file's lines in order.
        assert ids == ([f"log-{k}" for k in range(600)] + ["cake-01", "cake-02", "cake-03"]
                       + [f"log-{k}" for k in range(600, 1800)])
        assert one["transcripts"][5] == _transcript(5)
        listed = (await c.get("/api/transcripts")).json()
        assert [(t["count"], t["turns"]) for t in listed] == [(made["count"], made["turns"])]
        assert (await c.delete(f"/api/transcripts/{made['id']}")).status_code == 204
        assert _count_rows(db_url) == 0


async def test_an_error_in_file_n_line_m_is_reported_and_nothing_is_stored(
        running: Running, db_url: str) -> None:
    lines = _jsonl(1000, 300).decode().splitlines(keepends=True)
    lines[56] = '{"id": "broken", "turns": [\n'  # line 57: not JSON
    lines[79] = json.dumps({"id": "x", "turns": [{"speaker": "bot", "text": "hi"}]}) + "\n"
    files = [("a.jsonl", _jsonl(0, 500)), ("b.tsv", (CAKE / "cake-01.tsv").read_bytes()),
             ("c.jsonl", "".join(lines).encode()), ("d.jsonl", _jsonl(2000, 100))]
    async with running(**LARGE) as (_app, c):
        r = await _upload(c, "logs", files)
        assert r.status_code == 422, r.text
        found = [(e["file"], e.get("line"), e["pointer"]) for e in r.json()["errors"]]
        assert found == [("c.jsonl", 57, ""), ("c.jsonl", 80, "/turns/0/speaker")]
        assert "invalid JSON" in r.json()["errors"][0]["message"]
        assert (await c.get("/api/transcripts")).json() == []
        assert _count_rows(db_url) == 0
        # Past the turn limit on the way: 422, and nothing is stored either.
    async with running(max_transcript_turns=3_000, max_transcript_bytes=6_000_000) as (_a, c):
        r = await _upload(c, "logs", [("a.jsonl", _jsonl(0, 200)), ("b.jsonl", _jsonl(200, 200))])
        assert r.status_code == 422 and r.json()["errors"][0]["code"] == "too_many_turns"
        assert "log-300" in r.json()["errors"][0]["message"]
        assert (await c.get("/api/transcripts")).json() == [] and _count_rows(db_url) == 0


async def test_a_job_reads_its_set_in_pages(running: Running, db_url: str) -> None:
    n = 2 * stored_rows.PAGE + 37
    async with running(**LARGE) as (_app, c):
        r = await _upload(c, "logs", [("logs.jsonl", _jsonl(0, n))])
        assert r.status_code == 201, r.text
        set_id = r.json()["id"]
    # The app is gone (no runner to take the job): the worker's reading, in this process.
    db = Database(db_url)
    try:
        with db.write() as s, s.begin():
            row = SynthesisJob(transcript_set_id=set_id, status="running", params={},
                               progress=0.0, best_costs=[], owner=77, message="reading")
            s.add(row)
            s.flush()
            job_id = row.id
        assert [len(p) for p in stored_rows.pages(db, set_id)] == [stored_rows.PAGE] * 2 + [37]
        job = _Job(db, job_id, os.getppid(), 77)
        job.claimed = True
        stream = _StoredSet(job, set_id, "logs", n, progress=True)
        reading = iter(stream)
        # the second page is being read: the first one's progress is written
        first = [next(reading) for _ in range(stored_rows.PAGE + 1)]

        def shown() -> tuple[float, str]:
            with db.read() as s:
                row = s.execute(select(JOBS.c.progress, JOBS.c.message)
                                .where(JOBS.c.id == job_id)).one()
            return row[0], row[1]

        assert shown() == (READ_SHARE * stored_rows.PAGE / n,
                           f"reading transcripts: {stored_rows.PAGE} of {n}")
        read = [*first, *reading]
        assert [t.id for t in read] == [f"log-{k}" for k in range(n)]
        assert read[3].meta == {"n": 3} and read[3].source == "logs.json"
        assert shown() == (READ_SHARE, "preparing the search")
        # synthesis reads its log again: the same transcripts, and the progress stays
        assert [t.id for t in stream] == [t.id for t in read]
        assert shown() == (READ_SHARE, "preparing the search")
        # a set deleted while the job reads it is an error, not a shorter set
        with db.write() as s, s.begin():
            stored_rows.remove(s, set_id)
        with pytest.raises(DmplError, match="was deleted while the job read it"):
            list(stream)
    finally:
        db.dispose()


async def test_an_upload_past_its_body_limit_is_413_declared_or_streamed(running: Running,
                                                                          db_url: str) -> None:
    limit = upload_limit(3_000)
    async with running(max_transcript_bytes=3_000, max_body_bytes=10_000) as (_app, c):
        # Under the body limit but over max_transcript_bytes: the route's exact count.
        r = await _upload(c, "logs", [("a.jsonl", _jsonl(0, 3))])
        assert r.status_code == 413 and r.json()["errors"][0]["pointer"] == "/files"
        # Declared past the body limit: refused before a byte is spooled.
        r = await _upload(c, "logs", [("a.jsonl", _jsonl(0, 100))])
        assert r.status_code == 413 and str(limit) in r.json()["errors"][0]["message"]

        async def chunks() -> Any:  # no length declared: counted as it streams by
            yield b'--b\r\nContent-Disposition: form-data; name="files"; filename="a.jsonl"\r\n\r\n'
            for k in range(100):
                yield _jsonl(k, 1)
            yield b"\r\n--b--\r\n"

        r = await c.post("/api/transcripts", content=chunks(),
                         headers={"content-type": "multipart/form-data; boundary=b"})
        assert r.status_code == 413 and str(limit) in r.json()["errors"][0]["message"]
        assert (await c.get("/api/transcripts")).json() == [] and _count_rows(db_url) == 0
        # A streamed upload within the limit goes through.
        small = _jsonl(0, 1)

        async def one() -> Any:
            yield b'--b\r\nContent-Disposition: form-data; name="files"; filename="a.jsonl"\r\n\r\n'
            yield small
            yield b"\r\n--b--\r\n"

        r = await c.post("/api/transcripts", content=one(),
                         headers={"content-type": "multipart/form-data; boundary=b"})
        assert r.status_code == 201 and r.json()["count"] == 1, r.text
