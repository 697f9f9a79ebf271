"""Synthesis jobs: start one on a transcript set, follow it, cancel it."""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Query, Request
from fastapi.responses import StreamingResponse
from pydantic import BaseModel, ConfigDict, Field

from dmpl_core.errors import ValidationError
from dmpl_core.synthesis.locked import base_locks
from server.api._ids import Id
from server.api._route import ApiRoute
from server.api._schemas import Out, errors, sse
from server.db import policies as repo
from server.db.models import Policy, TranscriptSet
from server.deps import Services, Svc, rate_limited, require_token
from server.errors import ApiError, not_found
from server.jobs import _store
from server.jobs._store import FINAL, JobGone

router = APIRouter(prefix="/api/synthesis", tags=["synthesis"],
                   dependencies=[Depends(require_token)], route_class=ApiRoute)
POLL_SECONDS = 0.25


class SynthesisOptions(BaseModel):
    """Plan-MCMC settings (docs/synthesis.md); absent ones take the defaults of ``dmpl synth``."""

    model_config = ConfigDict(extra="forbid")
    iterations: int | None = Field(default=None, ge=1, le=1_000_000)
    chains: int | None = Field(default=None, ge=1, le=64)
    candidates: int | None = Field(default=None, ge=1, le=64)
    bins: int | None = Field(default=None, ge=1, le=1000)
    epsilon: float | None = Field(default=None, ge=0)
    temperature: float | None = Field(default=None, gt=0)
    literal_cost: float | None = Field(default=None, ge=0)
    rule_cost: float | None = Field(default=None, ge=0)
    progress_every: int | None = Field(default=None, ge=1)


class BasePolicy(BaseModel):
    """The policy synthesis starts from: its ``[locked]`` statements are kept."""

    model_config = ConfigDict(extra="forbid")
    policy_id: Id
    version: Id | None = None


class SynthesisBody(BaseModel):
    model_config = ConfigDict(extra="forbid")
    transcript_set_id: Id
    test_set_id: Id | None = None
    seed: int = Field(default=0, ge=0, lt=2**31)
    options: SynthesisOptions = Field(default_factory=SynthesisOptions)
    base: BasePolicy | None = None


class Job(Out):
    """A synthesis job as ``GET /api/synthesis/{id}`` shows it."""

    id: int
    status: str = Field(description="queued, running, cancelling, done, failed, cancelled "
                        "(interrupted: rows from before jobs were retried).")
    progress: float = Field(description="0 … 1.")
    attempts: int = Field(default=0, description="Runs begun: a job whose worker died runs "
                          "again, up to DMPL_SYNTHESIS_MAX_ATTEMPTS, before it is failed.")
    best_costs: list[Any] = Field(description="The best cost so far, per progress report.")
    message: str | None
    result: dict[str, Any] | None = Field(description="When done: {policy_id, version, "
                                          "report, scores: [{name, synthesized, baseline}]}.")
    transcript_set_id: int | None
    test_set_id: int | None
    seed: int | None
    options: dict[str, Any]
    created_at: str
    updated_at: str


def _check_base(svc: Services, base: BasePolicy) -> dict[str, int]:
    """The base's policy id and version (the latest when not given), checked here so that
    the job cannot fail on it: 404 for a missing one, 422 for a bad lock."""
    with svc.db.read() as s:
        policy = s.get(Policy, base.policy_id)
        if policy is None:
            raise ApiError(404, f"no policy with id {base.policy_id}", code="not_found",
                           pointer="/base/policy_id")
        number = base.version if base.version is not None else policy.latest_version
        version = repo.get_version(s, policy.id, number)
        if version is None:
            raise ApiError(404, f"policy {policy.id} has no version {number}", code="not_found",
                           pointer="/base/version")
        document = version.document
    try:
        base_locks(document)
    except ValidationError as exc:
        raise ApiError(422, f"the base policy cannot be kept: {exc.issues[0].message}",
                       errors=[{"pointer": f"/base/document{i.pointer}", "message": i.message,
                                "code": i.code,
                                **({"suggestion": i.suggestion} if i.suggestion else {})}
                               for i in exc.issues]) from None
    return {"policy_id": policy.id, "version": number}


def _check_sets(svc: Services, body: SynthesisBody) -> None:
    with svc.db.read() as s:
        for field, set_id in (("transcript_set_id", body.transcript_set_id),
                              ("test_set_id", body.test_set_id)):
            if set_id is None:
                continue
            t = s.get(TranscriptSet, set_id)
            if t is None:
                raise ApiError(404, f"no transcript set with id {set_id}", code="not_found",
                               pointer=f"/{field}")
            if t.problem is not None:
                raise ApiError(422, f"transcript set {set_id} cannot be read (stored before its "
                               "checks existed); upload it again", code="bad_set",
                               pointer=f"/{field}")
            if not t.count:
                raise ApiError(422, f"transcript set {set_id} is empty", code="empty_set",
                               pointer=f"/{field}")
            if not t.labelled:
                raise ApiError(422, f"transcript set {set_id} has no labelled system turn: "
                               "there is nothing to learn or score", code="empty_set",
                               pointer=f"/{field}")


async def _job(svc: Services, job_id: int) -> dict[str, Any]:
    try:
        job: dict[str, Any] = await svc.runtime.io(_store.get, svc.db, job_id)
    except JobGone:
        raise not_found("synthesis job", job_id) from None
    return job


@router.post("", status_code=202, dependencies=[rate_limited("jobs")], response_model=Job,
             responses=errors(401, 404, 413, 422, 429))
async def start(body: SynthesisBody, svc: Svc) -> dict[str, Any]:
    """Queue a job; it runs in a worker process. Follow it at ``/api/synthesis/{id}``."""
    await svc.runtime.io(_check_sets, svc, body)
    params: dict[str, Any] = {"seed": body.seed, "test_set_id": body.test_set_id,
                              "options": body.options.model_dump(exclude_none=True)}
    if body.base is not None:
        params["base"] = await svc.runtime.io(_check_base, svc, body.base)
    job: dict[str, Any] = await svc.runtime.io(
        _store.create, svc.db, body.transcript_set_id, params, svc.jobs.owner)
    svc.jobs.submit(job["id"])
    return job


@router.get("", response_model=list[Job], responses=errors(401, 422))
async def list_jobs(svc: Svc, limit: Annotated[int, Query(ge=1, le=1000)] = 100
                    ) -> list[dict[str, Any]]:
    jobs: list[dict[str, Any]] = await svc.runtime.io(_store.list_jobs, svc.db, limit)
    return jobs


@router.get("/{job_id}", response_model=Job, responses=errors(401, 404, 422))
async def get_job(job_id: Id, svc: Svc) -> dict[str, Any]:
    return await _job(svc, job_id)


@router.delete("/{job_id}", status_code=202, response_model=Job,
               responses=errors(401, 404, 409, 422))
async def cancel(job_id: Id, svc: Svc) -> dict[str, Any]:
    """Cancel a queued or running job (a running one stops within a fraction of a second)."""
    job = await _job(svc, job_id)
    if job["status"] in FINAL:
        raise ApiError(409, f"the job has already ended ({job['status']})", code="job_ended")
    out: dict[str, Any] = await svc.runtime.io(_store.cancel, svc.db, job_id)
    return out


@router.get("/{job_id}/stream", response_class=StreamingResponse,
            responses={**sse("Server-sent events: `data:` the job whenever it changes, the last "
                             "one final."), **errors(401, 404, 422)})
async def stream(job_id: Id, request: Request, svc: Svc) -> StreamingResponse:
    """Server-sent events: the job (as ``GET`` shows it) whenever it changes, ending
    with its final state."""
    first = await _job(svc, job_id)

    async def gen() -> AsyncIterator[str]:
        job, last = first, ""
        while True:
            data = json.dumps(job, separators=(",", ":"))
            if data != last:
                last = data
                yield f"data: {data}\n\n"
            if job["status"] in FINAL:
                return
            await asyncio.sleep(POLL_SECONDS)
            if await request.is_disconnected():
                return
            try:
                job = await svc.runtime.io(_store.get, svc.db, job_id)
            except JobGone:
                yield "event: closed\ndata: {}\n\n"
                return

    return StreamingResponse(gen(), media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
