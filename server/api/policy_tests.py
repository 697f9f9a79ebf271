"""A policy's saved test conversations: what the studio's "Run tests" replays.

A test is the seed of a conversation, the acts at its start, and each input with the
acts that answered it (semantics §9.1: the same seed and inputs give the same acts).
The server stores them; replaying is the studio's business, through the session API.
``GET …/tests/transcripts`` gives them as transcripts (``transcripts_of_tests``), for
``dmpl evaluate`` and "Learn from transcripts".
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Path, Response
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy.orm import Session

from server import stored_json
from server.api._ids import Id
from server.api._route import ApiRoute
from server.api._schemas import errors
from server.api.sessions import InputBody
from server.api.transcripts_of_tests import transcripts_of
from server.db import policy_tests as repo
from server.db.models import Policy, PolicyTest
from server.deps import Services, Svc, rate_limited, require_token
from server.errors import ApiError, not_found

router = APIRouter(prefix="/api/policies/{policy_id}/tests", tags=["policy tests"],
                   dependencies=[Depends(require_token)], route_class=ApiRoute)

_WRITE = rate_limited("policy_writes")  # a policy's tests are part of it
PolicyId = Annotated[Id, Path()]
TestId = Annotated[Id, Path()]


class TestStep(BaseModel):
    model_config = ConfigDict(extra="forbid")
    input: InputBody  # what the studio sent to the session's ``…/input``
    acts: list[Any] = Field(description="The act payloads the input was answered with.")


class PolicyTestCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=200)
    seed: int = Field(ge=0, lt=2**31, strict=True)
    start: list[Any] = Field(description="The act payloads before the first input.")
    steps: list[TestStep]


class PolicyTestUpdate(PolicyTestCreate):
    """The whole test again: ``PUT`` replaces name, seed and conversation."""


class PolicyTestPublic(BaseModel):
    id: int
    policy_id: int
    name: str
    seed: int
    start: list[Any]
    steps: list[dict[str, Any]] = Field(description="[{\"input\": {\"text\"?, \"intent\"?}, "
                                                    "\"acts\": [...]}]")
    created_at: str
    updated_at: str
    problem: str | None = Field(
        default=None, description="Set when the stored row cannot be read (written before the "
        "limits were checked): why, with a pointer; start and steps are then empty.")


class TranscriptTurn(BaseModel):
    speaker: Literal["system", "user"]
    intent: str | None
    text: str | None


class TranscriptOfTest(BaseModel):
    id: str = Field(description="From the test's name: lower-case ASCII letters, digits, "
                                "'.', '_' and '-', unique in the list.")
    meta: dict[str, Any] = Field(description="{\"source\": \"studio test\", \"policy_id\", "
                                             "\"policy\", \"test_id\", \"test\", \"seed\"}")
    turns: list[TranscriptTurn]


def _conversation(body: PolicyTestCreate, svc: Services) -> dict[str, Any]:
    """The stored form of the body's conversation; 422 for what JSON or a document could not
    hold (too deep, NaN), 413 past the document size limit: nothing stored can break a read."""
    steps = [{"input": step.input.model_dump(exclude_none=True), "acts": step.acts}
             for step in body.steps]
    conversation = {"start": body.start, "steps": steps}
    stored_json.check(body.start, "/start", svc.settings.max_document_bytes)
    stored_json.check(steps, "/steps", svc.settings.max_document_bytes)
    stored_json.check(conversation, "", svc.settings.max_document_bytes)
    return conversation


def _policy(s: Session, policy_id: int) -> Policy:
    policy = s.get(Policy, policy_id)
    if policy is None:
        raise not_found("policy", policy_id)
    return policy


def _test(s: Session, policy_id: int, test_id: int) -> PolicyTest:
    _policy(s, policy_id)
    test = repo.get(s, policy_id, test_id)
    if test is None:
        raise not_found(f"test of policy {policy_id}", test_id)
    return test


def _name_taken(name: str) -> ApiError:
    return ApiError(409, f"this policy has a test named {name!r}", code="conflict",
                    pointer="/name")


@router.get("", response_model=list[PolicyTestPublic], responses=errors(401, 404, 422))
def list_tests(policy_id: PolicyId, svc: Svc) -> list[dict[str, Any]]:
    """Every test of the policy, conversations included, oldest first."""
    with svc.db.read() as s:
        _policy(s, policy_id)
        return [repo.public(t) for t in repo.of_policy(s, policy_id)]


# Before "/{test_id}", which would otherwise take "transcripts" for an id (and refuse it).
@router.get("/transcripts", response_model=list[TranscriptOfTest],
            responses=errors(401, 404, 422))
def tests_as_transcripts(policy_id: PolicyId, svc: Svc) -> list[dict[str, Any]]:
    """Every test of the policy as a transcript (docs/transcripts.md, JSON), oldest first:
    the start's acts as system turns, then each input as a user turn and the acts that
    answered it. Tests with no turns are left out; no tests is ``[]``."""
    with svc.db.read() as s:
        policy = _policy(s, policy_id)
        # A row that cannot be read is left out here (it is flagged in GET …/tests).
        tests = [(t.id, t.name, t.seed, t.conversation) for t in repo.of_policy(s, policy_id)
                 if repo.unreadable(t) is None]
        name = policy.name
    return [t.to_json() for t in transcripts_of(policy_id, name, tests)]


@router.post("", status_code=201, response_model=PolicyTestPublic, dependencies=[_WRITE],
             responses=errors(401, 404, 409, 413, 422, 429))
def create_test(policy_id: PolicyId, body: PolicyTestCreate, svc: Svc) -> dict[str, Any]:
    conversation = _conversation(body, svc)
    with svc.db.write() as s, s.begin():
        _policy(s, policy_id)
        if repo.by_name(s, policy_id, body.name) is not None:
            raise _name_taken(body.name)
        return repo.public(repo.create(s, policy_id, body.name, body.seed, conversation))


@router.get("/{test_id}", response_model=PolicyTestPublic, responses=errors(401, 404, 422))
def get_test(policy_id: PolicyId, test_id: TestId, svc: Svc) -> dict[str, Any]:
    with svc.db.read() as s:
        return repo.public(_test(s, policy_id, test_id))


@router.put("/{test_id}", response_model=PolicyTestPublic, dependencies=[_WRITE],
            responses=errors(401, 404, 409, 413, 422, 429))
def replace_test(policy_id: PolicyId, test_id: TestId, body: PolicyTestUpdate,
                 svc: Svc) -> dict[str, Any]:
    conversation = _conversation(body, svc)
    with svc.db.write() as s, s.begin():
        test = _test(s, policy_id, test_id)
        other = repo.by_name(s, policy_id, body.name)
        if other is not None and other.id != test.id:
            raise _name_taken(body.name)
        repo.replace(s, test, body.name, body.seed, conversation)
        return repo.public(test)


@router.delete("/{test_id}", status_code=204, dependencies=[_WRITE],
               responses=errors(401, 404, 422, 429))
def delete_test(policy_id: PolicyId, test_id: TestId, svc: Svc) -> Response:
    with svc.db.write() as s, s.begin():
        s.delete(_test(s, policy_id, test_id))
    return Response(status_code=204)
