"""Authoring API: policies with immutable versions, and validation."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from fastapi import APIRouter, Depends, Request, Response
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy.orm import Session

from server._core import canonical_json, validate
from server.api._ids import Id
from server.api._route import ApiRoute
from server.api._schemas import Out, ValidationReport, errors
from server.db import policies as repo
from server.db.models import Policy
from server.deps import Services, Svc, author_of, rate_limited, require_token
from server.errors import ApiError, capped, not_found
from server.runtime.notify import announce_policy

router = APIRouter(prefix="/api", tags=["policies"],
                   dependencies=[Depends(require_token)], route_class=ApiRoute)


_WRITE = rate_limited("policy_writes")


class PolicyCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=200)
    document: Any
    public: bool = False
    message: str | None = None
    author: str | None = Field(
        default=None, max_length=200,
        description="Who saves: used when the token carries no display name; else 'api'.")


class PolicyUpdate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    document: Any
    message: str | None = None
    public: bool | None = None
    author: str | None = Field(
        default=None, max_length=200,
        description="Who saves: used when the token carries no display name; else 'api'.")


class PolicyPatch(BaseModel):
    model_config = ConfigDict(extra="forbid")
    public: bool | None = None
    name: str | None = Field(default=None, min_length=1, max_length=200)


class ValidateBody(BaseModel):
    model_config = ConfigDict(extra="forbid")
    document: Any


class PolicySummary(Out):
    id: int
    name: str
    version: int = Field(description="The latest version's number.")
    public: bool = Field(description="Whether the chat channel serves it without a token.")
    created_at: str
    updated_at: str
    description: str | None = Field(
        default=None, description="The latest document's description (in the list only).")


class PolicySaved(PolicySummary):
    created: bool = Field(description="False when the document equals the latest version "
                          "(by content hash): no version was added.")


class PolicyDetail(PolicySummary):
    document: Any = Field(description="The latest version's document.")


class VersionSummary(Out):
    number: int
    content_hash: str
    author: str | None
    message: str | None
    created_at: str


class VersionDetail(VersionSummary):
    document: Any


def check_size(svc: Services, document: Any) -> None:
    """Raise 413 for a document over the size limit (canonical JSON)."""
    size = len(canonical_json(document).encode())
    if size > svc.settings.max_document_bytes:
        raise ApiError(
            413,
            f"document is {size} bytes, over the limit of {svc.settings.max_document_bytes}",
            code="too_large",
            pointer="/document",
        )


def check_document(svc: Services, document: Any) -> None:
    """Raise 413 for an oversized document and 422 for an invalid one."""
    check_size(svc, document)
    report = validate(document)
    if not report["valid"]:
        raise ApiError(422, "invalid document", errors=report["errors"])


@contextmanager
def _writing(svc: Services) -> Iterator[Session]:
    """A write transaction on policies. After it, the chat channel's in-memory answers
    about policies are dropped; on PostgreSQL the other processes are told at commit."""
    try:
        with svc.db.write() as s, s.begin():
            yield s
            if svc.db.postgres:
                announce_policy(s)
    finally:
        svc.runtime.refs.forget_policies()


def _get(svc: Svc, s: Any, policy_id: int) -> Policy:
    policy: Policy | None = s.get(Policy, policy_id)
    if policy is None:
        raise not_found("policy", policy_id)
    return policy


@router.post("/policies", status_code=201, dependencies=[_WRITE], response_model=PolicySummary,
             responses=errors(401, 409, 413, 422, 429))
def create_policy(body: PolicyCreate, svc: Svc, request: Request) -> dict[str, Any]:
    check_document(svc, body.document)
    with _writing(svc) as s:
        if repo.by_name(s, body.name) is not None:
            raise ApiError(409, f"a policy named {body.name!r} exists", code="conflict",
                           pointer="/name")
        policy = repo.create(s, body.name, body.document, public=body.public,
                             author=author_of(request, body.author), message=body.message)
        s.flush()
        return repo.summary(policy)


@router.put("/policies/{policy_id}", dependencies=[_WRITE], response_model=PolicySaved,
            responses=errors(401, 404, 413, 422, 429))
def update_policy(policy_id: Id, body: PolicyUpdate, svc: Svc,
                  request: Request) -> dict[str, Any]:
    check_document(svc, body.document)
    with _writing(svc) as s:
        policy = _get(svc, s, policy_id)
        version, created = repo.add_version(
            s, policy, body.document, author=author_of(request, body.author),
            message=body.message
        )
        if body.public is not None:
            policy.public = body.public
        s.flush()
        return {**repo.summary(policy), "version": version.number, "created": created}


@router.patch("/policies/{policy_id}", dependencies=[_WRITE], response_model=PolicySummary,
              responses=errors(401, 404, 409, 413, 422, 429))
def patch_policy(policy_id: Id, body: PolicyPatch, svc: Svc) -> dict[str, Any]:
    with _writing(svc) as s:
        policy = _get(svc, s, policy_id)
        if body.name is not None and body.name != policy.name:
            if repo.by_name(s, body.name) is not None:
                raise ApiError(409, f"a policy named {body.name!r} exists", code="conflict",
                               pointer="/name")
            policy.name = body.name
        if body.public is not None:
            policy.public = body.public
        s.flush()
        return repo.summary(policy)


@router.get("/policies", response_model=list[PolicySummary], responses=errors(401))
def list_policies(svc: Svc) -> list[dict[str, Any]]:
    """Every policy, with the ``description`` of its latest version's document (or null)."""
    with svc.db.read() as s:
        return [{**repo.summary(p), "description": d} for p, d in repo.with_descriptions(s)]


@router.delete("/policies/{policy_id}", status_code=204, dependencies=[_WRITE],
               response_class=Response, responses=errors(401, 404, 422, 429))
async def delete_policy(policy_id: Id, svc: Svc) -> Response:
    """Delete a policy with its versions, saved tests and sessions (live ones are closed
    first, as ``DELETE /api/sessions/{id}`` does)."""
    for session_id in await svc.runtime.io(_session_ids, svc, policy_id):
        await svc.runtime.delete(session_id)
    await svc.runtime.io(_delete, svc, policy_id)
    return Response(status_code=204)


def _session_ids(svc: Services, policy_id: int) -> list[str]:
    with svc.db.read() as s:
        _get(svc, s, policy_id)
        return repo.session_ids(s, policy_id)


def _delete(svc: Services, policy_id: int) -> None:
    with svc.db.write() as s, s.begin():
        s.delete(_get(svc, s, policy_id))


@router.get("/policies/{policy_id}", response_model=PolicyDetail,
            responses=errors(401, 404, 422))
def get_policy(policy_id: Id, svc: Svc) -> dict[str, Any]:
    with svc.db.read() as s:
        policy = _get(svc, s, policy_id)
        return {**repo.summary(policy), "document": repo.latest(s, policy).document}


@router.get("/policies/{policy_id}/versions", response_model=list[VersionSummary],
            responses=errors(401, 404, 422))
def list_versions(policy_id: Id, svc: Svc) -> list[dict[str, Any]]:
    with svc.db.read() as s:
        _get(svc, s, policy_id)
        return [repo.version_json(v, False) for v in repo.versions(s, policy_id)]


@router.get("/policies/{policy_id}/versions/{number}", response_model=VersionDetail,
            responses=errors(401, 404, 422))
def get_version(policy_id: Id, number: Id, svc: Svc) -> dict[str, Any]:
    with svc.db.read() as s:
        _get(svc, s, policy_id)
        version = repo.get_version(s, policy_id, number)
        if version is None:
            raise not_found(f"version of policy {policy_id}", number)
        return repo.version_json(version, True)


@router.post("/validate", response_model=ValidationReport, responses=errors(401, 413, 422))
def validate_document(body: ValidateBody, svc: Svc) -> dict[str, Any]:
    check_size(svc, body.document)
    report = validate(body.document)
    limit = svc.settings.max_errors
    return {**report, **capped(report["errors"], limit), **capped(report["warnings"], limit,
                                                                "warnings")}


class WhoAmI(BaseModel):
    """The caller, as saves will record them."""

    name: str | None = Field(description="The display name the token carries, or null.")


@router.get("/whoami", response_model=WhoAmI, responses=errors(401))
async def whoami(request: Request) -> WhoAmI:
    name = getattr(request.state, "token_name", None)
    return WhoAmI(name=name if isinstance(name, str) else None)
