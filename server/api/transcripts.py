"""Transcript sets: uploaded files (the formats of docs/transcripts), stored for synthesis.

``POST /api/transcripts`` takes ``multipart/form-data`` with one or more ``files``
(JSON, JSON Lines or TSV; mixed is fine) and an optional ``name``, or JSON
``{"name", "transcripts": [...]}``. All or nothing: any problem in any file is a 422
listing every problem with its file, line or pointer, and nothing is stored.
An upload is at most ``max_transcript_bytes`` (413) and ``max_transcript_turns`` (422);
a set is stored with a document's limits on its JSON (``server.stored_json``).
"""

from __future__ import annotations

import json
from pathlib import PurePath
from typing import Any

from fastapi import APIRouter, Depends, Request, Response
from pydantic import Field
from sqlalchemy import select
from starlette.datastructures import UploadFile

from dmpl_core.errors import TranscriptError
from dmpl_core.synthesis import Transcript, load_files
from server import stored_json
from server.api._ids import Id
from server.api._route import ApiRoute
from server.api._schemas import Out, errors
from server.bodies import may_hold_unkeepable, parse_json, unkeepable
from server.db.models import TranscriptSet, iso
from server.deps import Svc, rate_limited, require_token
from server.errors import ApiError, body_error, not_found

router = APIRouter(prefix="/api/transcripts", tags=["transcripts"],
                   dependencies=[Depends(require_token)], route_class=ApiRoute)
MAX_NAME = 200


class TranscriptSetSummary(Out):
    id: int
    name: str
    count: int = Field(description="Transcripts in the set.")
    turns: int = Field(description="Turns in all of them.")
    created_at: str
    problem: str | None = Field(default=None, description="Set when the stored set cannot be "
                                "read (written before the limits were checked): why.")


class TranscriptSetDetail(TranscriptSetSummary):
    transcripts: list[dict[str, Any]] = Field(description="The core's JSON form: "
                                              "[{id, meta, turns: [{speaker, intent, text}]}].")


def _unreadable(t: TranscriptSet) -> str | None:
    """Why a stored set cannot be served (a row from before the checks), or ``None``."""
    data = t.transcripts
    if not isinstance(data, list) or not all(
            isinstance(x, dict) and isinstance(x.get("turns", []), list) for x in data):
        return "the stored set is not a list of transcripts"
    found = stored_json.problem(data)
    return None if found is None else f"the stored set at {found[0] or '/'}: {found[1]}"


def _json(t: TranscriptSet, full: bool) -> dict[str, Any]:
    why = _unreadable(t)
    data: list[Any] = t.transcripts if why is None else []
    out: dict[str, Any] = {"id": t.id, "name": t.name, "count": len(data),
                           "turns": sum(len(x.get("turns", [])) for x in data),
                           "created_at": iso(t.created_at)}
    if why is not None:
        out["problem"] = why
    if full:
        out["transcripts"] = data
    return out


def _check_upload(svc: Svc, files: list[tuple[str, bytes]]) -> None:
    size = sum(len(content) for _name, content in files)
    limit = svc.settings.max_transcript_bytes
    if size > limit:
        raise ApiError(413, f"the transcript files are {size} bytes together, over the limit "
                       f"of {limit} (max_transcript_bytes)", code="too_large", pointer="/files")


def _check_parsed(svc: Svc, transcripts: list[Transcript]) -> list[dict[str, Any]]:
    """The set as it is stored; 422 past the turn limit or a document's JSON limits."""
    limit = svc.settings.max_transcript_turns
    turns = 0
    for t in transcripts:
        turns += len(t.turns)
        if turns > limit:
            raise ApiError(422, f"more than {limit} turns in this upload (transcript {t.id!r} "
                           f"passes it; max_transcript_turns): split it into smaller sets",
                           code="too_many_turns", pointer="/files")
    data = [x.to_json() for x in transcripts]
    found = stored_json.problem(data)
    if found is not None:
        where, reason = found
        i = int(where.split("/")[1])  # /<index>/...: say which transcript
        raise ApiError(422, f"transcript {transcripts[i].id!r}: {reason} (as a document may be)",
                       code="invalid", pointer="/transcripts" + where)
    return data


def _problems(exc: TranscriptError) -> ApiError:
    errors = []
    for p in exc.problems:
        item: dict[str, Any] = {"pointer": p.pointer or "", "message": f"{p.location()}: {p.reason}",
                                "code": "bad_transcript", "file": p.file}
        if p.line is not None:
            item["line"] = p.line
        errors.append(item)
    return ApiError(422, "bad transcripts", errors=errors)


async def _files_of(request: Request) -> tuple[str | None, list[tuple[str, bytes]]]:
    """``(name, [(file name, content)])`` from a multipart form or a JSON body."""
    kind = request.headers.get("content-type", "")
    if kind.startswith(("multipart/form-data", "application/x-www-form-urlencoded")):
        form = await request.form()
        name = form.get("name")
        files = []
        for key, value in form.multi_items():
            if isinstance(value, UploadFile):
                files.append((PurePath(value.filename or key).name, await value.read()))
            elif key != "name":
                raise ApiError(422, f"unexpected form field {key!r} (send files and a name)",
                               code="invalid", pointer=f"/{key}")
        return (name if isinstance(name, str) else None), files
    try:
        body = parse_json(await request.body())
    except json.JSONDecodeError as exc:
        item = body_error(exc)
        if item["code"] == "malformed_json":
            item["message"] += " (send multipart/form-data with files, or JSON)"
        raise ApiError(422, item["message"], errors=[item]) from None
    if not isinstance(body, dict) or not isinstance(body.get("transcripts"), list):
        raise ApiError(422, "a JSON body is {\"name\", \"transcripts\": [...]}", code="invalid",
                       pointer="/transcripts")
    name = body.get("name")
    if name is not None and not isinstance(name, str):
        raise ApiError(422, "name must be a string", code="invalid", pointer="/name")
    data = json.dumps(body["transcripts"], ensure_ascii=False).encode()
    return name, [("transcripts.json", data)]


def _check_keepable(transcripts: list[Transcript]) -> None:
    """422 for a text the database cannot keep (U+0000, a lone surrogate) or a number JSON
    cannot hold, in any transcript: the importer takes them, SQLite or PostgreSQL would not."""
    problems = []
    for t in transcripts:
        bad = unkeepable(t.to_json())
        if bad is not None:
            pointer, why = bad
            problems.append({"pointer": pointer, "code": "bad_transcript", "file": t.source,
                             "message": f"{t.source}: transcript {t.id!r} at {pointer}: {why}"})
    if problems:
        raise ApiError(422, "bad transcripts", errors=problems)


def _store(svc: Svc, name: str, transcripts: list[Transcript]) -> dict[str, Any]:
    data = _check_parsed(svc, transcripts)
    with svc.db.write() as s, s.begin():
        if s.scalars(select(TranscriptSet).where(TranscriptSet.name == name)).first():
            raise ApiError(409, f"a transcript set named {name!r} exists", code="conflict",
                           pointer="/name")
        t = TranscriptSet(name=name, transcripts=data)
        s.add(t)
        s.flush()
        return _json(t, False)


_UPLOAD = {"requestBody": {"required": True, "content": {
    "multipart/form-data": {"schema": {"type": "object", "required": ["files"], "properties": {
        "name": {"type": "string"},
        "files": {"type": "array", "items": {"type": "string", "format": "binary"}}}}},
    "application/json": {"schema": {"type": "object", "required": ["transcripts"], "properties": {
        "name": {"type": "string"}, "transcripts": {"type": "array", "items": {}}}}},
}}}


@router.post("", status_code=201, openapi_extra=_UPLOAD, dependencies=[rate_limited("uploads")],
             response_model=TranscriptSetSummary, responses=errors(400, 401, 409, 413, 422, 429))
async def create(request: Request, svc: Svc) -> dict[str, Any]:
    """Upload a transcript set (see the module's description for the two forms)."""
    name, files = await _files_of(request)
    if not files:
        raise ApiError(422, "no transcript files given (form field 'files')", code="invalid",
                       pointer="/files")
    _check_upload(svc, files)
    if name is not None and not 1 <= len(name.strip()) <= MAX_NAME:
        raise ApiError(422, f"name must have 1 to {MAX_NAME} characters", code="invalid",
                       pointer="/name")
    for value, pointer in [(name, "/name"), *((f, "/files") for f, _ in files)]:
        bad = unkeepable(value)
        if bad is not None:
            raise ApiError(422, f"{value!r}: {bad[1]}", code="invalid", pointer=pointer)
    try:
        transcripts = await svc.runtime.io(load_files, files)
    except TranscriptError as exc:
        raise _problems(exc) from None
    if any(may_hold_unkeepable(data) for _, data in files):
        await svc.runtime.io(_check_keepable, transcripts)
    name = name.strip() if name else PurePath(files[0][0]).stem or "transcripts"
    out: dict[str, Any] = await svc.runtime.io(_store, svc, name, transcripts)
    return out


@router.get("", response_model=list[TranscriptSetSummary], responses=errors(401))
def list_sets(svc: Svc) -> list[dict[str, Any]]:
    with svc.db.read() as s:
        return [_json(t, False) for t in s.scalars(select(TranscriptSet).order_by(TranscriptSet.id))]


@router.get("/{set_id}", response_model=TranscriptSetDetail, responses=errors(401, 404, 422))
def get_set(set_id: Id, svc: Svc) -> dict[str, Any]:
    with svc.db.read() as s:
        t = s.get(TranscriptSet, set_id)
        if t is None:
            raise not_found("transcript set", set_id)
        return _json(t, True)


@router.delete("/{set_id}", status_code=204, responses=errors(401, 404, 422))
def delete_set(set_id: Id, svc: Svc) -> Response:
    with svc.db.write() as s, s.begin():
        t = s.get(TranscriptSet, set_id)
        if t is None:
            raise not_found("transcript set", set_id)
        s.delete(t)
    return Response(status_code=204)
