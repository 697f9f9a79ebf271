"""A policy's saved test conversations: each endpoint, its bad inputs, the cascade, and
their download as transcripts that the synthesis importer reads and a policy scores on."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import Running
from sqlalchemy import delete, func, select
from srv_helpers import acts, make_policy
from srv_policies import ECHO, ENDER

from dmpl_core import load_program
from dmpl_core.cli import main as dmpl_main
from dmpl_core.synthesis import PolicyReplayer, Transcript, evaluate, load_files, load_transcripts
from dmpl_core.synthesis.forcing import input_kwargs
from server.db.models import Policy, PolicyTest

pytestmark = pytest.mark.anyio

SAYS_HI: dict[str, Any] = {
    "name": "says hi",
    "seed": 3,
    "start": ["say something"],
    "steps": [
        {"input": {"text": "hi"}, "acts": ["you said: hi"]},
        {"input": {"text": "yo", "intent": "greet"}, "acts": [{"text": "x", "n": None}, 1.5]},
    ],
}


def _conversation(t: dict[str, Any]) -> dict[str, Any]:
    return {k: t[k] for k in ("name", "seed", "start", "steps")}


async def _create(client: httpx.AsyncClient, pid: int, body: dict[str, Any]) -> dict[str, Any]:
    r = await client.post(f"/api/policies/{pid}/tests", json=body)
    assert r.status_code == 201, r.text
    out: dict[str, Any] = r.json()
    return out


async def test_create_get_list_replace_delete(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    base = f"/api/policies/{pid}/tests"
    assert (await client.get(base)).json() == []
    made = await _create(client, pid, SAYS_HI)
    assert _conversation(made) == SAYS_HI  # payloads come back as sent, nulls included
    assert made["policy_id"] == pid and made["created_at"] == made["updated_at"]
    assert (await client.get(f"{base}/{made['id']}")).json() == made
    second = await _create(client, pid, {"name": "empty", "seed": 0, "start": [], "steps": []})
    assert [t["name"] for t in (await client.get(base)).json()] == ["says hi", "empty"]

    changed = {**SAYS_HI, "name": "says hi twice", "seed": 4, "steps": SAYS_HI["steps"][:1]}
    r = await client.put(f"{base}/{made['id']}", json=changed)
    assert r.status_code == 200, r.text
    assert _conversation(r.json()) == changed and r.json()["id"] == made["id"]
    assert r.json()["created_at"] == made["created_at"]
    assert r.json()["updated_at"] >= made["updated_at"]
    assert _conversation((await client.get(f"{base}/{made['id']}")).json()) == changed

    r = await client.delete(f"{base}/{made['id']}")
    assert r.status_code == 204 and r.content == b""
    assert (await client.get(f"{base}/{made['id']}")).status_code == 404
    assert [t["id"] for t in (await client.get(base)).json()] == [second["id"]]


async def test_a_recorded_conversation_is_stored_as_the_session_gave_it(
        client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    started = (await client.post("/api/sessions", json={"policy_id": pid, "seed": 5})).json()
    answer = (await client.post(f"/api/sessions/{started['id']}/input",
                                json={"text": "cake"})).json()
    body = {"name": "cake", "seed": 5, "start": acts(started["events"]),
            "steps": [{"input": {"text": "cake"}, "acts": acts(answer["events"])}]}
    made = await _create(client, pid, body)
    assert made["start"] == ["say something"]
    assert made["steps"] == [{"input": {"text": "cake"}, "acts": ["you said: cake", "say something"]}]


async def test_tests_belong_to_their_policy(client: httpx.AsyncClient) -> None:
    echo = await make_policy(client, ECHO)
    ender = await make_policy(client, ENDER)
    made = await _create(client, echo, SAYS_HI)
    # The same name in another policy is another test.
    other = await _create(client, ender, SAYS_HI)
    assert other["id"] != made["id"]
    assert [t["id"] for t in (await client.get(f"/api/policies/{ender}/tests")).json()] == [
        other["id"]]
    wrong = f"/api/policies/{ender}/tests/{made['id']}"
    assert (await client.get(wrong)).status_code == 404
    assert (await client.put(wrong, json=SAYS_HI)).status_code == 404
    assert (await client.delete(wrong)).status_code == 404
    assert (await client.get(f"/api/policies/{echo}/tests/{made['id']}")).status_code == 200


async def test_missing_policy_or_test_is_404(client: httpx.AsyncClient) -> None:
    missing = "/api/policies/999/tests"
    for r in (await client.get(missing), await client.post(missing, json=SAYS_HI),
              await client.get(f"{missing}/1"), await client.put(f"{missing}/1", json=SAYS_HI),
              await client.delete(f"{missing}/1")):
        assert r.status_code == 404, r.text
        assert r.json()["errors"][0]["code"] == "not_found"
        assert "policy" in r.json()["errors"][0]["message"]
    pid = await make_policy(client, ECHO)
    base = f"/api/policies/{pid}/tests"
    for r in (await client.get(f"{base}/7"), await client.put(f"{base}/7", json=SAYS_HI),
              await client.delete(f"{base}/7")):
        assert r.status_code == 404, r.text
        assert r.json()["errors"][0]["message"] == f"no test of policy {pid} with id 7"
    assert (await client.get(base)).json() == []


async def test_a_taken_name_is_409(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    base = f"/api/policies/{pid}/tests"
    first = await _create(client, pid, SAYS_HI)
    r = await client.post(base, json={**SAYS_HI, "seed": 9})
    assert r.status_code == 409
    assert r.json()["errors"] == [{"pointer": "/name", "code": "conflict",
                                   "message": "this policy has a test named 'says hi'"}]
    second = await _create(client, pid, {**SAYS_HI, "name": "other"})
    r = await client.put(f"{base}/{second['id']}", json=SAYS_HI)
    assert r.status_code == 409 and r.json()["errors"][0]["pointer"] == "/name"
    # Keeping its own name is no conflict.
    r = await client.put(f"{base}/{first['id']}", json={**SAYS_HI, "seed": 1})
    assert r.status_code == 200 and r.json()["seed"] == 1
    stored = (await client.get(base)).json()
    assert [(t["name"], t["seed"]) for t in stored] == [("says hi", 1), ("other", 3)]


@pytest.mark.parametrize(("body", "pointer"), [
    ({k: v for k, v in SAYS_HI.items() if k != "name"}, "/name"),
    ({k: v for k, v in SAYS_HI.items() if k != "seed"}, "/seed"),
    ({k: v for k, v in SAYS_HI.items() if k != "start"}, "/start"),
    ({k: v for k, v in SAYS_HI.items() if k != "steps"}, "/steps"),
    ({**SAYS_HI, "name": ""}, "/name"),
    ({**SAYS_HI, "name": "x" * 201}, "/name"),
    ({**SAYS_HI, "seed": -1}, "/seed"),
    ({**SAYS_HI, "seed": 2**31}, "/seed"),
    ({**SAYS_HI, "seed": "3"}, "/seed"),
    ({**SAYS_HI, "start": "say something"}, "/start"),
    ({**SAYS_HI, "extra": 1}, "/extra"),
    ({**SAYS_HI, "steps": [{"input": {}, "acts": []}]}, "/steps/0/input"),
    ({**SAYS_HI, "steps": [{"input": {"text": 5}, "acts": []}]}, "/steps/0/input/text"),
    ({**SAYS_HI, "steps": [{"input": {"text": "a", "x": 1}, "acts": []}]}, "/steps/0/input/x"),
    ({**SAYS_HI, "steps": [{"input": {"text": "a"}}]}, "/steps/0/acts"),
    ({**SAYS_HI, "steps": [{"input": {"text": "a"}, "acts": {}}]}, "/steps/0/acts"),
    ({**SAYS_HI, "steps": {"input": {"text": "a"}, "acts": []}}, "/steps"),
    ([SAYS_HI], ""),
])
async def test_a_malformed_body_is_422_with_its_pointer(
        client: httpx.AsyncClient, body: Any, pointer: str) -> None:
    pid = await make_policy(client, ECHO)
    made = await _create(client, pid, {**SAYS_HI, "name": "kept"})
    for r in (await client.post(f"/api/policies/{pid}/tests", json=body),
              await client.put(f"/api/policies/{pid}/tests/{made['id']}", json=body)):
        assert r.status_code == 422, r.text
        assert pointer in [e["pointer"] for e in r.json()["errors"]], r.json()
    assert [_conversation(t) for t in (await client.get(f"/api/policies/{pid}/tests")).json()] \
        == [{**SAYS_HI, "name": "kept"}]


async def test_numbers_json_cannot_hold_and_broken_json_are_422(
        client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    base = f"/api/policies/{pid}/tests"
    headers = {"content-type": "application/json"}
    sent = (b'{"name": "n", "seed": 0, "start": [], "steps": [{"input": {"text": "a"},'
            b' "acts": ["ok", {"x/y": [NaN]}]}]}')
    r = await client.post(base, content=sent, headers=headers)
    assert r.status_code == 422
    assert r.json()["errors"][0]["pointer"] == "/steps/0/acts/1/x~1y/0"
    r = await client.post(base, content=b'{"name": "n", "seed": 0, "start": [Infinity], '
                          b'"steps": []}', headers=headers)
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"] == "/start/0"
    r = await client.post(base, content=b'{"name": "n",\n "seed": }', headers=headers)
    assert r.status_code == 422 and "line 2" in r.json()["errors"][0]["message"]
    assert (await client.get(base)).json() == []


async def test_bad_ids_in_the_path_are_422(client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, ECHO)
    for path in ("/api/policies/abc/tests", f"/api/policies/{pid}/tests/abc",
                 f"/api/policies/{2**40}/tests", f"/api/policies/{pid}/tests/{2**40}",
                 f"/api/policies/{pid}/tests/0"):
        r = await client.get(path)
        assert r.status_code == 422, (path, r.text)
        assert r.json()["errors"][0]["in"] == "path"


async def test_the_token_and_the_body_limit_apply(running: Running) -> None:
    async with running(max_body_bytes=2000) as (_app, client):
        pid = await make_policy(client, ECHO)
        base = f"/api/policies/{pid}/tests"
        assert (await client.get(base, headers={"Authorization": "Bearer nope"})).status_code \
            == 401
        r = await client.post(base, json=SAYS_HI, headers={"Authorization": "Bearer nope"})
        assert r.status_code == 401
        big = {**SAYS_HI, "start": ["x" * 3000]}
        assert (await client.post(base, json=big)).status_code == 413
        assert (await client.get(base)).json() == []


async def test_deleting_the_policy_deletes_its_tests(running: Running) -> None:
    async with running() as (app, client):
        doomed = await make_policy(client, ECHO)
        kept = await make_policy(client, ENDER)
        await _create(client, doomed, SAYS_HI)
        await _create(client, doomed, {**SAYS_HI, "name": "two"})
        survivor = await _create(client, kept, SAYS_HI)
        db = app.state.services.db
        with db.write() as s, s.begin():
            s.execute(delete(Policy).where(Policy.id == doomed))
        with db.read() as s:
            owners = s.execute(select(PolicyTest.policy_id, func.count()).group_by(
                PolicyTest.policy_id)).all()
        assert [tuple(o) for o in owners] == [(kept, 1)]
        assert (await client.get(f"/api/policies/{doomed}/tests")).status_code == 404
        assert (await client.get(f"/api/policies/{kept}/tests")).json() == [survivor]


# Labelled acts (objects with an intent, and a string), an unlabelled one with text, one with
# neither, and forks on the input's intent: what a saved test can hold, for the transcripts.
# It ends after its second answer.
GREETER: dict[str, Any] = {
    "dmpl": "1.0",
    "name": "greeter",
    "intents": {"yes": ["yes", "sure", "ok"], "no": ["no", "nope"]},
    "main": {"@do": [
        {"@act": {"`intent`": "`greeting.hello`", "`text`": "`Hello! Ready?`"}},
        {"@act": {"`n`": 1}},
        {"await": ["input"], "@fork": [
            {"if": ["input", "`yes`"], "@do": [
                {"@act": "`great`"}, {"@act": {"`text`": "`Let's go.`"}}]},
            {"if": ["input", "`no`"], "@act": {"`intent`": "`question.sure`", "`text`": None}},
        ]},
        {"await": ["input"], "@fork": [
            {"if": ["input", "`no`"], "@act": {"`intent`": "`greeting.bye`", "`text`": "`Bye.`"}},
            {"@act": {"`intent`": "`question.again`", "`text`": "`Once more?`"}},
        ]},
        {"@pop": "`done`"},
    ]},
}

# The greeter's conversation: what the session says at the start and to each input.
GREETER_TURNS = [
    ("system", "greeting.hello", "Hello! Ready?"),
    ("system", None, '{"n": 1}'),
    ("user", None, "sure"),
    ("system", "great", "great"),
    ("system", None, "Let's go."),
    ("user", "no", None),
    ("system", "greeting.bye", "Bye."),
]


async def _record(client: httpx.AsyncClient, pid: int, name: str, seed: int,
                  inputs: list[dict[str, str]]) -> dict[str, Any]:
    """Talk to the policy and save the conversation as a test, as the studio does."""
    started = (await client.post("/api/sessions", json={"policy_id": pid, "seed": seed})).json()
    steps = []
    for given in inputs:
        r = await client.post(f"/api/sessions/{started['id']}/input", json=given)
        assert r.status_code == 200, r.text
        steps.append({"input": given, "acts": acts(r.json()["events"])})
    return await _create(client, pid, {"name": name, "seed": seed,
                                       "start": acts(started["events"]), "steps": steps})


async def _download(client: httpx.AsyncClient, pid: int, tmp_path: Path) -> Path:
    r = await client.get(f"/api/policies/{pid}/tests/transcripts")
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/json"
    path = tmp_path / "greeter-tests.json"
    path.write_bytes(r.content)
    return path


def _turns(t: Transcript) -> list[tuple[str, str | None, str | None]]:
    return [(x.speaker, x.intent, x.text) for x in t.turns]


async def test_saved_tests_download_as_transcripts_the_importer_reads(
        client: httpx.AsyncClient, tmp_path: Path) -> None:
    pid = await make_policy(client, GREETER)
    greeter = await _record(client, pid, "Says sure, then no!", 4,
                            [{"text": "sure"}, {"intent": "no"}])
    assert greeter["start"] == [{"intent": "greeting.hello", "text": "Hello! Ready?"}, {"n": 1}]
    # A second name with the same id, a name with nothing safe in it, and a test with no turns.
    await _create(client, pid, {**SAYS_HI, "name": "says sure then no"})
    await _create(client, pid, {**SAYS_HI, "name": "/ñ/", "start": [""], "steps": [
        {"input": {"text": "yo", "intent": "greet"}, "acts": [{"text": ""}, ["a"], None]}]})
    await _create(client, pid, {"name": "empty", "seed": 0, "start": [], "steps": []})

    path = await _download(client, pid, tmp_path)
    got = load_transcripts([path])  # the importer of `dmpl evaluate` and of synthesis
    assert [t.id for t in got] == ["says-sure-then-no", "says-sure-then-no-2", "n"]
    first = got[0]
    assert _turns(first) == GREETER_TURNS
    assert first.meta == {"source": "studio test", "policy_id": pid, "policy": "greeter",
                          "test_id": greeter["id"], "test": "Says sure, then no!", "seed": 4}
    # Each user turn is sent back to the policy as the input the session received.
    user = [t for t in first.turns if t.speaker == "user"]
    assert [input_kwargs(t) for t in user] == [{"text": "sure"}, {"intent": "no"}]
    # SAYS_HI: string acts are their own intent and text; an object with a text but no intent
    # is unlabelled; a payload with neither (a number) is unlabelled with its JSON as text.
    assert _turns(got[1]) == [
        ("system", "say something", "say something"), ("user", None, "hi"),
        ("system", "you said: hi", "you said: hi"), ("user", "greet", "yo"),
        ("system", None, "x"), ("system", None, "1.5")]
    assert [input_kwargs(t) for t in got[1].turns if t.speaker == "user"] == [
        {"text": "hi"}, {"text": "yo", "intent": "greet"}]
    assert _turns(got[2]) == [
        ("system", None, '""'), ("user", "greet", "yo"), ("system", None, '{"text": ""}'),
        ("system", None, '["a"]'), ("system", None, "null")]
    # The same file through the upload's importer (and as the server stores transcript sets).
    uploaded = load_files([(path.name, path.read_bytes())])
    assert [t.to_json() for t in uploaded] == [t.to_json() for t in got]
    r = await client.post("/api/transcripts", files={"files": (path.name, path.read_bytes())})
    assert r.status_code == 201, r.text


async def test_a_policy_scores_1_on_its_own_saved_conversation(
        client: httpx.AsyncClient, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pid = await make_policy(client, GREETER)
    await _record(client, pid, "sure then no", 4, [{"text": "sure"}, {"intent": "no"}])
    await _record(client, pid, "no then again", 4, [{"intent": "no"}, {"text": "yes"}])
    path = await _download(client, pid, tmp_path)
    got = load_transcripts([path])
    assert [t.id for t in got] == ["sure-then-no", "no-then-again"]
    assert _turns(got[1])[2:] == [("user", "no", None), ("system", "question.sure", None),
                                  ("user", None, "yes"),
                                  ("system", "question.again", "Once more?")]

    report = evaluate(PolicyReplayer(load_program(GREETER), seed=4), got)
    forced = [[(e["predicted"], e["actual"]) for e in t["teacher_forced"]]
              for t in report["transcripts"]]
    assert forced == [
        [("greeting.hello",) * 2, ("great",) * 2, ("greeting.bye",) * 2],
        [("greeting.hello",) * 2, ("question.sure",) * 2, ("question.again",) * 2]]
    assert report["summary"]["accuracy"] == 1.0 and report["summary"]["n_scored"] == 6
    assert report["summary"]["alignment"] == 1.0

    # The command a writer runs on the downloaded file says the same.
    policy = tmp_path / "greeter.json"
    policy.write_text(json.dumps(GREETER))
    assert dmpl_main(["evaluate", str(policy), str(path), "--json", "--seed", "4"]) == 0
    summary = json.loads(capsys.readouterr().out)["summary"]
    assert summary == {"accuracy": 1.0, "alignment": 1.0, "n_scored": 6}


async def test_transcripts_of_no_tests_is_an_empty_list_and_of_no_policy_404(
        client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, GREETER)
    url = f"/api/policies/{pid}/tests/transcripts"
    assert (await client.get(url)).json() == []
    await _create(client, pid, {"name": "empty", "seed": 0, "start": [], "steps": []})
    assert (await client.get(url)).json() == []  # a test without turns is no transcript
    # Only this policy's tests.
    other = await make_policy(client, ECHO)
    await _create(client, other, SAYS_HI)
    assert (await client.get(url)).json() == []
    assert [t["id"] for t in (await client.get(
        f"/api/policies/{other}/tests/transcripts")).json()] == ["says-hi"]
    r = await client.get("/api/policies/999/tests/transcripts")
    assert r.status_code == 404 and r.json()["errors"][0]["code"] == "not_found"
    r = await client.get(f"/api/policies/{2**40}/tests/transcripts")
    assert r.status_code == 422 and r.json()["errors"][0]["in"] == "path"
    r = await client.get(url, headers={"Authorization": "Bearer nope"})
    assert r.status_code == 401
