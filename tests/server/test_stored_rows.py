"""What the service stores is checked on write with a document's limits, and every read path
survives a row that is bad already (issue 12 item 2)."""

from __future__ import annotations

from typing import Any

import pytest
from conftest import Running
from srv_helpers import make_policy
from srv_policies import ECHO

from server.db.models import PolicyTest, TranscriptSet, utcnow
from server.stored_json import MAX_STORED_DEPTH, problem

pytestmark = pytest.mark.anyio


def _nested(levels: int) -> Any:
    value: Any = "x"
    for _ in range(levels):
        value = [value]
    return value


GOOD: dict[str, Any] = {"name": "fine", "seed": 1, "start": ["hello"],
                        "steps": [{"input": {"text": "hi"}, "acts": ["you said: hi"]}]}


async def test_a_deep_start_or_act_is_refused_and_nothing_is_stored(running: Running) -> None:
    async with running() as (_app, client):
        pid = await make_policy(client, ECHO)
        base = f"/api/policies/{pid}/tests"
        # past the body parser's nesting limit the body is malformed JSON; within it, a stored
        # conversation is still held to the documents' depth
        r = await client.post(base, json={**GOOD, "start": [_nested(400)]})
        assert r.status_code == 422 and r.json()["errors"][0]["code"] == "malformed_json"
        r = await client.post(base, json={**GOOD, "start": [_nested(200)]})
        assert r.status_code == 422
        error = r.json()["errors"][0]
        assert error["code"] == "too_deep"
        assert error["pointer"] == "/start/0" + "/0" * (MAX_STORED_DEPTH - 1)
        deep_act = {**GOOD, "steps": [{"input": {"text": "hi"}, "acts": [{"a": _nested(150)}]}]}
        r = await client.post(base, json=deep_act)
        assert r.status_code == 422 and r.json()["errors"][0]["pointer"].startswith("/steps/0/acts/0/a/")
        assert (await client.get(base)).json() == []
        created = (await client.post(base, json=GOOD)).json()
        r = await client.put(f"{base}/{created['id']}", json={**GOOD, "start": [_nested(400)]})
        assert r.status_code == 422
        assert (await client.get(f"{base}/{created['id']}")).json()["start"] == ["hello"]
        # as deep as a document may be is fine
        r = await client.post(base, json={**GOOD, "name": "edge", "start": [_nested(MAX_STORED_DEPTH - 2)]})
        assert r.status_code == 201, r.text


async def test_a_conversation_past_the_document_size_is_413(running: Running) -> None:
    async with running(max_document_bytes=5_000) as (_app, client):
        pid = await make_policy(client, ECHO)
        base = f"/api/policies/{pid}/tests"
        r = await client.post(base, json={**GOOD, "start": ["x" * 6_000]})
        assert r.status_code == 413 and r.json()["errors"][0]["pointer"] == "/start"
        assert (await client.get(base)).json() == []


@pytest.mark.parametrize("bad", [
    {"start": [_nested(400)], "steps": []},
    {"start": [], "steps": [{"input": {"text": "hi"}, "acts": [_nested(300)]}]},
    "not a conversation",
    {"start": "no list", "steps": []},
    {"start": [], "steps": [{"input": "hi"}]},
])
async def test_every_read_path_survives_a_bad_row(running: Running, bad: Any) -> None:
    async with running() as (app, client):
        pid = await make_policy(client, ECHO)
        base = f"/api/policies/{pid}/tests"
        good = (await client.post(base, json=GOOD)).json()
        db = app.state.services.db
        with db.write() as s, s.begin():  # as a row written before the checks existed
            row = PolicyTest(policy_id=pid, name="broken", seed=2, conversation=bad,
                             created_at=utcnow(), updated_at=utcnow())
            s.add(row)
            s.flush()
            bad_id = row.id
        listed = await client.get(base)
        assert listed.status_code == 200
        body = listed.json()
        assert [t["id"] for t in body] == [good["id"], bad_id]
        assert body[0] == good
        flagged = body[1]
        assert flagged["problem"] and (flagged["start"], flagged["steps"]) == ([], [])
        one = await client.get(f"{base}/{bad_id}")
        assert one.status_code == 200 and one.json()["problem"] == flagged["problem"]
        transcripts = await client.get(f"{base}/transcripts")
        assert transcripts.status_code == 200
        assert [t["meta"]["test_id"] for t in transcripts.json()] == [good["id"]]
        # the writer can repair it: saving it again replaces the bad conversation
        fixed = await client.put(f"{base}/{bad_id}", json={**GOOD, "name": "broken"})
        assert fixed.status_code == 200 and fixed.json().get("problem") is None
        assert (await client.delete(f"{base}/{bad_id}")).status_code == 204


def test_the_check_itself_has_no_depth_limit() -> None:
    assert problem(_nested(100_000)) == ("/0" * MAX_STORED_DEPTH, f"nested more than {MAX_STORED_DEPTH} levels deep")
    assert problem({"a": [1.5, {"b": float("nan")}]}) == ("/a/1/b", "NaN and infinities are not JSON numbers")
    assert problem({"a": [1, "x", None, True]}) is None


async def test_a_bad_transcript_set_row_breaks_no_read(running: Running) -> None:
    # A set whose old JSON column was not a list of transcripts (stored before the checks)
    # comes out of migration 0005 with no rows and a problem (test_migrations checks that).
    async with running() as (app, client):
        db = app.state.services.db
        with db.write() as s, s.begin():
            row = TranscriptSet(name="old", count=3, turns=9, labelled=True,
                                problem="the stored set is not a list of transcripts")
            s.add(row)
            s.flush()
            set_id = row.id
        listed = await client.get("/api/transcripts")
        assert listed.status_code == 200
        assert [(t["id"], t["count"], bool(t["problem"])) for t in listed.json()] == [(set_id, 0, True)]
        one = await client.get(f"/api/transcripts/{set_id}")
        assert one.status_code == 200 and one.json()["transcripts"] == []
        r = await client.post("/api/synthesis", json={"transcript_set_id": set_id})
        assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/transcript_set_id"
        assert (await client.delete(f"/api/transcripts/{set_id}")).status_code == 204
