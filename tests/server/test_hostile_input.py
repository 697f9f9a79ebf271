"""Hostile input (issue 12, items 5–7 and 9): out-of-range ids, values no database can keep,
bodies no parser should try, and a channel that tells nothing to a caller without a token.
Each answer is a 4xx in the one error shape, never a 500, and nothing is stored."""

from __future__ import annotations

import json
from typing import Any

import httpx
import pytest
from srv_helpers import make_policy, make_session
from srv_policies import ECHO

pytestmark = pytest.mark.anyio
HOOK = "/webhooks/rest/webhook"
NO_AUTH = {"Authorization": ""}
JSON = {"content-type": "application/json"}
HUGE = 2**63  # SQLite's integers end at 2**63 - 1; PostgreSQL's INTEGER at 2**31 - 1
BIG = 2**31  # the first id past the columns


async def _send(client: httpx.AsyncClient, method: str, path: str, body: Any) -> httpx.Response:
    """``body`` as ``json.dumps`` writes it: ASCII, with ``\\ud800`` escapes (httpx's own
    encoder would refuse a lone surrogate before sending)."""
    return await client.request(method, path, content=json.dumps(body).encode(), headers=JSON)


def _where(r: httpx.Response) -> list[tuple[str, str | None]]:
    assert r.status_code == 422, (r.status_code, r.text)
    return [(e["pointer"], e.get("in")) for e in r.json()["errors"]]


async def test_ids_past_the_columns_are_422_everywhere(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    sid = (await make_session(client, pid))["id"]
    r = await client.post("/api/transcripts", json={"name": "t", "transcripts": [
        {"id": "a", "turns": [{"speaker": "system", "intent": "hi", "text": "hi"}]}]})
    assert r.status_code == 201, r.text
    for n in (HUGE, BIG):
        for method, path in (("GET", f"/api/policies/{n}"), ("GET", f"/api/policies/{n}/versions"),
                             ("GET", f"/api/policies/{pid}/versions/{n}"),
                             ("PUT", f"/api/policies/{n}"), ("PATCH", f"/api/policies/{n}"),
                             ("GET", f"/api/transcripts/{n}"), ("DELETE", f"/api/transcripts/{n}"),
                             ("GET", f"/api/synthesis/{n}"), ("DELETE", f"/api/synthesis/{n}"),
                             ("GET", f"/api/synthesis/{n}/stream"),
                             ("GET", f"/api/policies/{n}/tests")):
            body = {"document": ECHO} if method == "PUT" else {} if method == "PATCH" else None
            r = await client.request(method, path, json=body)
            assert any(where == "path" for _, where in _where(r)), (path, r.text)
        for params, path in (({"policy_id": n}, "/api/sessions"),
                             ({"after": n}, f"/api/sessions/{sid}/events"),
                             ({"after": n}, f"/api/sessions/{sid}/stream")):
            r = await client.get(path, params=params)
            assert (f"/{next(iter(params))}", "query") in _where(r), (path, r.text)
        for path, body, pointer in (
                ("/api/sessions", {"policy_id": n}, "/policy_id"),
                ("/api/sessions", {"policy_id": pid, "version": n}, "/version"),
                (f"/api/sessions/{sid}/ack", {"seq": n}, "/seq"),
                ("/api/synthesis", {"transcript_set_id": n}, "/transcript_set_id"),
                ("/api/synthesis", {"transcript_set_id": 1, "test_set_id": n}, "/test_set_id"),
                ("/api/synthesis", {"transcript_set_id": 1, "base": {"policy_id": n}},
                 "/base/policy_id")):
            r = await client.post(path, json=body)
            assert (pointer, None) in _where(r), (path, body, r.text)
    r = await client.get(f"/api/sessions/{sid}/stream", headers={"Last-Event-ID": str(HUGE)})
    assert ("/last-event-id", "header") in _where(r)
    assert len((await client.get("/api/sessions")).json()) == 1
    assert (await client.get("/api/synthesis")).json() == []


async def test_the_channel_answers_401_before_it_tells_policies_apart(
        client: httpx.AsyncClient) -> None:
    await make_policy(client, ECHO)  # private
    msg = {"sender": "w", "message": "hey"}
    answers = []
    for ref in ("echo", "nonexistent", str(HUGE), "1", "99"):
        r = await client.post(HOOK, params={"policy": ref}, json=msg, headers=NO_AUTH)
        answers.append((r.status_code, r.json()))
    assert all(a == answers[0] for a in answers) and answers[0][0] == 401, answers
    # With the token, an unknown policy is a plain 404 (an id past the column too).
    for ref in ("nonexistent", str(HUGE), "²"):
        r = await client.post(HOOK, params={"policy": ref}, json=msg)
        assert r.status_code == 404 and r.json()["errors"][0]["pointer"] == "?policy", r.text
    assert (await client.get("/api/sessions")).json() == []


LONE = "x\ud800y"


async def test_values_no_database_can_keep_are_422_with_their_pointer(
        client: httpx.AsyncClient) -> None:
    """A lone surrogate cannot be encoded as UTF-8 (SQLite's and the hash's encoding), U+0000
    is refused by PostgreSQL's text and JSONB, and NaN is no JSON number: each is a 422 at its
    pointer, on either database, wherever it is in the body."""
    pid = await make_policy(client, ECHO)
    doc_with = {**ECHO, "main": {"@act": "`hi`", "note": LONE}}
    cases: list[tuple[str, Any, str]] = [
        ("/api/validate", {"document": doc_with}, "/document/main/note"),
        ("/api/policies", {"name": "s", "document": doc_with}, "/document/main/note"),
        ("/api/policies", {"name": LONE, "document": ECHO}, "/name"),
        ("/api/policies", {"name": "nul\x00", "document": ECHO}, "/name"),
        ("/api/policies", {"name": "k", "document": {**ECHO, "a\x00b": 1}}, "/document/a\x00b"),
        ("/api/sessions", {"document": {**ECHO, "x": [LONE]}}, "/document/x/0"),
        ("/api/compile", {"text": LONE}, "/text"),
        ("/api/format", {"document": {"x": LONE}}, "/document/x"),
        ("/api/transcripts", {"name": LONE, "transcripts": []}, "/name"),
        ("/api/transcripts", {"name": "t", "transcripts": [{"id": "a", "turns": [
            {"speaker": "user", "text": "a\x00"}]}]}, "/transcripts/0/turns/0/text"),
        (HOOK + "?policy=echo", {"sender": "s", "message": LONE}, "/message"),
        (HOOK + "?policy=echo", {"sender": "\x00", "message": "hi"}, "/sender"),
        (f"/api/policies/{pid}/tests", {"name": "t", "seed": 0, "start": [LONE], "steps": []},
         "/start/0"),
    ]
    for path, body, pointer in cases:
        r = await _send(client, "POST", path, body)
        assert r.status_code == 422, (path, r.status_code, r.text)
        assert pointer in [e["pointer"] for e in r.json()["errors"]], (path, r.text)
    r = await _send(client, "PUT", f"/api/policies/{pid}", {"document": doc_with})
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/document/main/note"
    r = await client.post("/api/policies", content=b'{"name": "n", "document": {"x": NaN}}',
                          headers=JSON)
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/document/x"
    # Ids and names in the URL: a NUL names nothing.
    assert (await client.get("/api/sessions/a%00b")).status_code == 422
    r = await client.post(HOOK, params={"policy": "a\x00"}, json={"sender": "s", "message": "m"})
    assert r.status_code == 422, r.text
    # A surrogate pair is a character like any other.
    r = await _send(client, "POST", "/api/validate", {"document": {**ECHO, "x": "\ud83d\ude00"}})
    assert r.status_code == 200, r.text
    assert [p["name"] for p in (await client.get("/api/policies")).json()] == ["echo"]
    assert len((await client.get(f"/api/policies/{pid}/versions")).json()) == 1
    assert (await client.get("/api/transcripts")).json() == []
    assert (await client.get("/api/sessions")).json() == []


DEEP = b"[" * 100_000 + b"]" * 100_000


@pytest.mark.parametrize("path", ["/api/policies", "/api/validate", "/api/transcripts",
                                  "/api/sessions", HOOK + "?policy=echo"])
async def test_bodies_no_parser_should_try_are_the_malformed_json_422(
        client: httpx.AsyncClient, path: str) -> None:
    digits = b"9" * 5000
    bodies = {
        "invalid UTF-8": (b'{"name": "\xff\xfe", "document": {}}', "invalid UTF-8", 1, 11),
        "deep": (b'{"document": ' + DEEP + b"}", "nested deeper than", 1, 269),
        "long number": (b'{"document":\n [' + digits + b"]}", "more than 4300 digits", 2, 3),
        "syntax": (b'{"document": }', "Expecting value", 1, 14),
        "deep in a string": (b'{"document": "' + b"[" * 1000 + b'", }', "Expecting property name", 1, 1018),
    }
    for what, (body, reason, line, column) in bodies.items():
        r = await client.post(path, content=body, headers=JSON)
        assert r.status_code == 422, (what, r.status_code, r.text[:300])
        errors = r.json()["errors"]
        assert [e["code"] for e in errors] == ["malformed_json"], (what, errors)
        message = errors[0]["message"]
        assert reason in message and f"line {line} column {column}:" in message, (what, message)
    assert (await client.get("/api/policies")).json() == []


async def test_a_deep_document_within_the_parser_gets_the_validators_pointer(
        client: httpx.AsyncClient) -> None:
    """200 levels parse (the parser's bound is above the validator's), and the validator says
    where the document is too deep, as it does for any bad document."""
    deep: Any = "`x`"
    for _ in range(200):
        deep = [deep]
    r = await client.post("/api/validate", json={"document": {**ECHO, "main": {"@act": deep}}})
    assert r.status_code == 200 and not r.json()["valid"], r.text
    assert any(e["pointer"].startswith("/main/@act/0/0") for e in r.json()["errors"]), r.text
    r = await client.post("/api/policies", json={"name": "d", "document": {
        **ECHO, "main": {"@act": deep}}})
    assert r.status_code == 422, r.text
    assert any(e["pointer"].startswith("/main/@act/0/0") for e in r.json()["errors"]), r.text


async def test_uploaded_files_no_parser_should_try_are_422_with_their_file(
        client: httpx.AsyncClient) -> None:
    """The same limits for transcript files sent as a form (the importer reads them)."""
    turn = '{"id": "a", "turns": [{"speaker": "user", "text": %s}]}'
    files = {
        "deep.json": DEEP,
        "lone.json": (turn % '"x\\ud800"').encode(),
        "nul.json": (turn % '"a\\u0000b"').encode(),
        "nul.tsv": b"agent\tintent\tutterance\nuser\thi\ta\x00b\n",
        "latin1.tsv": b"agent\tintent\tutterance\nuser\thi\tcaf\xe9\n",
        "digits.json": (turn % ("1" * 5000)).encode(),
    }
    for name, content in files.items():
        r = await client.post("/api/transcripts", files={"files": (name, content)})
        assert r.status_code == 422, (name, r.status_code, r.text[:300])
        errors = r.json()["errors"]
        assert errors and all(e.get("file") == name for e in errors), (name, errors)
    r = await client.post("/api/transcripts", data={"name": "a\x00b"},
                          files={"files": ("ok.tsv", b"agent\tintent\tutterance\nuser\thi\thi\n")})
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/name", r.text
    assert (await client.get("/api/transcripts")).json() == []
