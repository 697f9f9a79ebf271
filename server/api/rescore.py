"""Re-scoring an edited learned policy on the transcripts its synthesis job scored it on.

``POST /api/synthesis/{job_id}/rescore {"document"}``: the job's policy as learned and the
draft, each scored with the metrics of ``dmpl evaluate`` (teacher-forced next-action
accuracy, free-run alignment) on the job's test set (its training set when it had none),
with the job's seed; the answer gives both figures per metric and the transcripts whose
figures changed.
"""

from __future__ import annotations

import asyncio
from typing import Any, Literal

from fastapi import APIRouter, Depends
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy.orm import Session

from dmpl_core import load_program
from dmpl_core.synthesis import PolicyReplayer, Transcript, evaluate, transcript_from_json
from server.api._ids import Id
from server.api._route import ApiRoute
from server.api._schemas import errors
from server.api.policies import check_document
from server.db import policies as repo
from server.db import transcripts as rows
from server.db.models import SynthesisJob, TranscriptSet
from server.deps import Services, Svc, require_token
from server.errors import ApiError, not_found

router = APIRouter(prefix="/api/synthesis", tags=["synthesis"],
                   dependencies=[Depends(require_token)], route_class=ApiRoute)


class RescoreBody(BaseModel):
    model_config = ConfigDict(extra="forbid")
    document: Any = Field(description="The edited policy (a draft: validated, not stored).")


class MetricChange(BaseModel):
    name: str = Field(description="next-action accuracy or free-run alignment")
    before: float = Field(description="the policy as synthesis made it")
    after: float = Field(description="the edited policy")
    change: float


class TranscriptChange(BaseModel):
    id: str
    scored: int = Field(description="labelled system turns of the transcript")
    correct_before: int
    correct_after: int
    alignment_before: float | None
    alignment_after: float | None


class Rescore(BaseModel):
    on: Literal["test set", "training set"]
    transcript_set_id: int
    n_transcripts: int
    metrics: list[MetricChange]
    changed: list[TranscriptChange] = Field(description="the transcripts whose figures changed")


def _transcripts(s: Session, row: TranscriptSet) -> list[Transcript]:
    """A stored set back in the core model (its rows are the core's JSON), page by page."""
    return [transcript_from_json(d, f"{row.name}.json") for start in range(0, row.count, rows.PAGE)
            for d in rows.page(s, row.id, start)]


def _inputs(svc: Services, job_id: int) -> tuple[Any, list[Transcript], str, int, int]:
    """The learned document, the transcripts it was scored on, which set, its id, the seed."""
    with svc.db.read() as s:
        job = s.get(SynthesisJob, job_id)
        if job is None:
            raise not_found("synthesis job", job_id)
        result = job.result or {}
        if job.status != "done" or "policy_id" not in result:
            raise ApiError(409, f"the job has no policy to compare with (it is {job.status})",
                           code="job_not_done")
        params = dict(job.params)
        test_id = params.get("test_set_id")
        set_id = int(test_id) if test_id is not None else int(job.transcript_set_id or 0)
        row = s.get(TranscriptSet, set_id)
        if row is None:
            raise ApiError(409, f"transcript set {set_id}, which the job was scored on, was "
                           "deleted", code="set_gone")
        if row.problem is not None:
            raise ApiError(409, f"transcript set {set_id} cannot be read: {row.problem}",
                           code="bad_set")
        version = repo.get_version(s, int(result["policy_id"]), int(result.get("version", 1)))
        if version is None:
            raise ApiError(409, "the learned policy was deleted: nothing to compare with",
                           code="policy_gone")
        return (version.document, _transcripts(s, row),
                "test set" if test_id is not None else "training set", set_id,
                int(params.get("seed", 0)))


def _compare(before: Any, after: Any, transcripts: list[Transcript], seed: int
             ) -> tuple[list[MetricChange], list[TranscriptChange]]:
    a = evaluate(PolicyReplayer(load_program(before), seed=seed), transcripts)
    b = evaluate(PolicyReplayer(load_program(after), seed=seed), transcripts)
    metrics = [MetricChange(name=name, before=a["summary"][key], after=b["summary"][key],
                            change=b["summary"][key] - a["summary"][key])
               for name, key in (("next-action accuracy", "accuracy"),
                                 ("free-run alignment", "alignment"))]
    changed = [
        TranscriptChange(id=x["id"], scored=len(x["teacher_forced"]), correct_before=x["correct"],
                         correct_after=y["correct"], alignment_before=x["alignment"],
                         alignment_after=y["alignment"])
        for x, y in zip(a["transcripts"], b["transcripts"], strict=True)
        if (x["correct"], x["alignment"], x["free_run"]) != (y["correct"], y["alignment"],
                                                             y["free_run"])
    ]
    return metrics, changed


@router.post("/{job_id}/rescore", response_model=Rescore,
             responses=errors(401, 404, 409, 413, 422))
async def rescore(job_id: Id, body: RescoreBody, svc: Svc) -> Rescore:
    """Score an edit of the job's policy beside the policy as learned (both run here, in a
    thread: a few seconds for tens of transcripts)."""
    await svc.runtime.io(check_document, svc, body.document)
    before, transcripts, on, set_id, seed = await svc.runtime.io(_inputs, svc, job_id)
    metrics, changed = await asyncio.to_thread(_compare, before, body.document, transcripts, seed)
    return Rescore(on=on, transcript_set_id=set_id, n_transcripts=len(transcripts),  # type: ignore[arg-type]
                   metrics=metrics, changed=changed)
