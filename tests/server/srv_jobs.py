"""Helpers for the synthesis job tests: uploads and waiting on a job."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx

from server.jobs._worker import READ_SHARE

CAKE = Path(__file__).parent / "data" / "cake"
TRAIN = [CAKE / f"cake-0{i}.tsv" for i in range(1, 6)]
TEST = [CAKE / f"cake-0{i}.tsv" for i in (6, 7)]


async def upload(client: httpx.AsyncClient, name: str, paths: list[Path]) -> int:
    files = [("files", (p.name, p.read_bytes(), "text/tab-separated-values")) for p in paths]
    r = await client.post("/api/transcripts", data={"name": name}, files=files)
    assert r.status_code == 201, r.text
    return int(r.json()["id"])


async def wait_job(client: httpx.AsyncClient, job_id: int,
                   until: Callable[[dict[str, Any]], bool], timeout: float = 60) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while True:
        job: dict[str, Any] = (await client.get(f"/api/synthesis/{job_id}")).json()
        if until(job):
            return job
        assert time.monotonic() < deadline, f"job never got there: {job}"
        await asyncio.sleep(0.05)


def is_running(job: dict[str, Any]) -> bool:
    """Running and searching (the first ``READ_SHARE`` of the progress is the reading)."""
    return job["status"] == "running" and job["progress"] > READ_SHARE


def before_search(job: dict[str, Any]) -> bool:
    """Running, and still reading the transcripts or preparing the search."""
    return job["status"] == "running" and job["progress"] <= READ_SHARE


# Long enough that the job is still running when the test acts on it.
LONG = {"iterations": 1_000_000, "chains": 1}
