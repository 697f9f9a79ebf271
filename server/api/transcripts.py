"""Transcript sets: uploaded files (the formats of docs/transcripts), stored for synthesis.

``POST /api/transcripts`` takes ``multipart/form-data`` with one or more ``files``
(JSON, JSON Lines or TSV; mixed is fine) and an optional ``name``, or JSON
``{"name", "transcripts": [...]}``. All or nothing: any problem in any file is a 422
listing every problem with its file, line or pointer, and nothing is stored.
An upload is at most ``max_transcript_bytes`` (413) and ``max_transcript_turns`` (422);
a set is stored with a document's limits on its JSON (``server.stored_json``).

Streamed: Starlette spools each file to disk; the files are read one at a time (a JSON Lines
file line by line), once to check everything and once, in one transaction, to store a row
per transcript (``server.db.transcripts``). No step holds the whole set.
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterator
from contextlib import AsyncExitStack
from dataclasses import dataclass
from pathlib import PurePath
from typing import IO, Any

from fastapi import APIRouter, Depends, Request, Response
from pydantic import Field
from sqlalchemy import select
from starlette.datastructures import UploadFile
from starlette.responses import StreamingResponse

from dmpl_core.errors import TranscriptError
from dmpl_core.synthesis import Transcript, TranscriptReader
from server import stored_json
from server.api._ids import Id
from server.api._route import ApiRoute
from server.api._schemas import Out, errors
from server.bodies import parse_json, unkeepable
from server.db import transcripts as rows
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


def _json(t: TranscriptSet) -> dict[str, Any]:
    """The summary; the detail streams its transcripts after it (``_detail``)."""
    unreadable = t.problem is not None
    out: dict[str, Any] = {"id": t.id, "name": t.name, "count": 0 if unreadable else t.count,
                           "turns": 0 if unreadable else t.turns, "created_at": iso(t.created_at)}
    if unreadable:
        out["problem"] = t.problem
    return out


Upload = list[tuple[str, IO[bytes]]]
"""The uploaded files, each a (spooled) binary file, read as a stream twice: once to check
the whole upload, once to store it."""


@dataclass
class _Tally:
    """What the checking pass found: the set's figures."""

    count: int = 0
    turns: int = 0
    labelled: bool = False


def _check_upload(svc: Svc, size: int) -> None:
    limit = svc.settings.max_transcript_bytes
    if size > limit:
        raise ApiError(413, f"the transcript files are {size} bytes together, over the limit "
                       f"of {limit} (max_transcript_bytes)", code="too_large", pointer="/files")


def _problems(exc: TranscriptError) -> ApiError:
    errors = []
    for p in exc.problems:
        item: dict[str, Any] = {"pointer": p.pointer or "", "message": f"{p.location()}: {p.reason}",
                                "code": "bad_transcript", "file": p.file}
        if p.line is not None:
            item["line"] = p.line
        errors.append(item)
    return ApiError(422, "bad transcripts", errors=errors)


def _stream(files: Upload) -> tuple[TranscriptReader, Iterator[Transcript]]:
    """The upload's transcripts, one file after the other, each parsed as it is read."""
    reader = TranscriptReader()

    def each() -> Iterator[Transcript]:
        for name, stream in files:
            stream.seek(0)
            yield from reader.read(stream, name)

    return reader, each()


def _check(svc: Svc, files: Upload) -> _Tally:
    """The checking pass, one transcript at a time: parse problems (all of them, with file and
    line), the turn limit, what the database cannot keep, a document's JSON limits. 422 on
    any; nothing is stored yet."""
    limit = svc.settings.max_transcript_turns
    tally = _Tally()
    unkept: list[dict[str, Any]] = []
    reader, transcripts = _stream(files)
    for t in transcripts:
        tally.turns += len(t.turns)
        if tally.turns > limit:
            if reader.failed:  # the file's own problems first: they are what to fix
                break
            raise ApiError(422, f"more than {limit} turns in this upload (transcript {t.id!r} "
                           f"passes it; max_transcript_turns): split it into smaller sets",
                           code="too_many_turns", pointer="/files")
        data = t.to_json()
        bad = unkeepable(data)
        if bad is not None:
            # the importer takes them, SQLite or PostgreSQL would not
            unkept.append({"pointer": bad[0], "code": "bad_transcript", "file": t.source,
                           "message": f"{t.source}: transcript {t.id!r} at {bad[0]}: {bad[1]}"})
        elif not unkept and not reader.failed:
            found = stored_json.problem(data)
            if found is not None:
                raise ApiError(422, f"transcript {t.id!r}: {found[1]} (as a document may be)",
                               code="invalid", pointer=f"/transcripts/{tally.count}{found[0]}")
        tally.labelled = tally.labelled or any(x.speaker == "system" and x.labelled
                                               for x in t.turns)
        tally.count += 1
    try:
        reader.finish()
    except TranscriptError as exc:
        raise _problems(exc) from None
    if unkept:
        raise ApiError(422, "bad transcripts", errors=unkept)
    return tally


def _store(svc: Svc, name: str, files: Upload, tally: _Tally) -> dict[str, Any]:
    """The storing pass: the set and a row per transcript in one transaction (parsed again
    from the spooled files, so the write lock is held for the inserts only)."""
    with svc.db.write() as s, s.begin():
        if s.scalars(select(TranscriptSet).where(TranscriptSet.name == name)).first():
            raise ApiError(409, f"a transcript set named {name!r} exists", code="conflict",
                           pointer="/name")
        t = TranscriptSet(name=name, count=tally.count, turns=tally.turns,
                          labelled=tally.labelled)
        s.add(t)
        s.flush()
        _reader, transcripts = _stream(files)
        stored = rows.add(s, t.id, (x.to_json() for x in transcripts))
        if stored != tally.count:  # the files changed between the passes: keep nothing
            raise ApiError(500, "the upload changed while it was stored", code="internal")
        return _json(t)


async def _files_of(request: Request, svc: Svc, stack: AsyncExitStack
                    ) -> tuple[str | None, Upload, int]:
    """``(name, files, bytes)`` from a multipart form (files spooled to disk by Starlette)
    or a JSON body (bounded by the body limit)."""
    kind = request.headers.get("content-type", "")
    if kind.startswith(("multipart/form-data", "application/x-www-form-urlencoded")):
        # A file holds at least one turn: the turn limit bounds the files too.
        form = await request.form(max_files=svc.settings.max_transcript_turns)
        stack.push_async_callback(form.close)
        name = form.get("name")
        files: Upload = []
        size = 0
        for key, value in form.multi_items():
            if isinstance(value, UploadFile):
                files.append((PurePath(value.filename or key).name, value.file))
                size += value.size if value.size is not None else _size(value.file)
            elif key != "name":
                raise ApiError(422, f"unexpected form field {key!r} (send files and a name)",
                               code="invalid", pointer=f"/{key}")
        return (name if isinstance(name, str) else None), files, size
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
    return name, [("transcripts.json", io.BytesIO(data))], len(data)


def _size(stream: IO[bytes]) -> int:
    stream.seek(0, io.SEEK_END)
    return stream.tell()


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
    async with AsyncExitStack() as stack:
        name, files, size = await _files_of(request, svc, stack)
        if not files:
            raise ApiError(422, "no transcript files given (form field 'files')", code="invalid",
                           pointer="/files")
        _check_upload(svc, size)
        if name is not None and not 1 <= len(name.strip()) <= MAX_NAME:
            raise ApiError(422, f"name must have 1 to {MAX_NAME} characters", code="invalid",
                           pointer="/name")
        for value, pointer in [(name, "/name"), *((f, "/files") for f, _ in files)]:
            bad = unkeepable(value)
            if bad is not None:
                raise ApiError(422, f"{value!r}: {bad[1]}", code="invalid", pointer=pointer)
        tally = await svc.runtime.io(_check, svc, files)
        name = name.strip() if name else PurePath(files[0][0]).stem or "transcripts"
        out: dict[str, Any] = await svc.runtime.io(_store, svc, name, files, tally)
        return out


@router.get("", response_model=list[TranscriptSetSummary], responses=errors(401))
def list_sets(svc: Svc) -> list[dict[str, Any]]:
    with svc.db.read() as s:
        return [_json(t) for t in s.scalars(select(TranscriptSet).order_by(TranscriptSet.id))]


@router.get("/{set_id}", response_model=TranscriptSetDetail, responses=errors(401, 404, 422))
def get_set(set_id: Id, svc: Svc) -> Response:
    """The set with its transcripts, streamed: written a page of rows at a time."""
    with svc.db.read() as s:
        t = s.get(TranscriptSet, set_id)
        if t is None:
            raise not_found("transcript set", set_id)
        head = _json(t)
        unreadable = t.problem is not None
    return StreamingResponse(_detail(svc, set_id, head, unreadable), media_type="application/json")


def _detail(svc: Svc, set_id: int, head: dict[str, Any], unreadable: bool) -> Iterator[bytes]:
    """``head`` with its ``transcripts`` as JSON text, page by page (a page per read
    transaction; a set's rows never change, so the pages are of one set)."""
    yield json.dumps(head, ensure_ascii=False).encode()[:-1] + b', "transcripts": ['
    if not unreadable:
        first = True
        for found in rows.pages(svc.db, set_id):
            text = ", ".join(json.dumps(d, ensure_ascii=False) for d in found)
            yield (text if first else ", " + text).encode()
            first = False
    yield b"]}"


@router.delete("/{set_id}", status_code=204, responses=errors(401, 404, 422))
def delete_set(set_id: Id, svc: Svc) -> Response:
    with svc.db.write() as s, s.begin():
        t = s.get(TranscriptSet, set_id)
        if t is None:
            raise not_found("transcript set", set_id)
        rows.remove(s, set_id)
        s.delete(t)
    return Response(status_code=204)
