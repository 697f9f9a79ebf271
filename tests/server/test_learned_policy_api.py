"""A learned policy in the service (issue 10): backend events sent as events, and an edit
re-scored on the conversations its job scored it on."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import httpx
import pytest
from srv_jobs import TEST, TRAIN, upload, wait_job

from dmpl_core.synthesis.emit import rules_of

pytestmark = pytest.mark.anyio
FINAL = ("done", "failed", "cancelled", "interrupted")
STAR = Path(__file__).parents[1] / "synthesis" / "data" / "star" / "train"

LISTENER = {"dmpl": "1.0", "intents": {"yes": ["yes"]}, "main": {"@fork": [
    {"if": ["input", "`query_success`"], "@act": "`found it`"},
    {"if": ["input"], "@act": ["+", "`heard `", ["to_str", ["get", "`intent`", "_input"]],
                               "` / `", ["to_str", ["get", "`text`", "_input"]]]},
]}}


async def test_an_event_is_an_intent_without_words(client: httpx.AsyncClient) -> None:
    s = (await client.post("/api/sessions", json={"document": LISTENER})).json()
    r = await client.post(f"/api/sessions/{s['id']}/input", json={"event": "query_success"})
    assert r.status_code == 200, r.text
    assert [e["payload"] for e in r.json()["events"] if e["type"] == "act"] == ["found it"]
    r = await client.post(f"/api/sessions/{s['id']}/input", json={"event": "query_failure"})
    # the NLU never reads an event: its intent is its name, and it has no text
    assert [e["payload"] for e in r.json()["events"] if e["type"] == "act"] == [
        "heard query_failure / null"]
    log = (await client.get(f"/api/sessions/{s['id']}/events")).json()["events"]
    inputs = [e for e in log if e["type"] == "input"]
    assert [(e.get("text"), e.get("intent")) for e in inputs] == [
        (None, "query_success"), (None, "query_failure")]
    for bad in ({"event": "x", "text": "hi"}, {"event": "x", "intent": "yes"}, {"event": ""}, {}):
        r = await client.post(f"/api/sessions/{s['id']}/input", json=bad)
        assert r.status_code == 422, bad


async def _job(client: httpx.AsyncClient, train: list[Path], test: list[Path] | None) -> dict[str, Any]:
    files = [("files", (p.name, p.read_bytes())) for p in train]
    r = await client.post("/api/transcripts", data={"name": f"set {train[0].name}"}, files=files)
    assert r.status_code == 201, r.text
    body: dict[str, Any] = {"transcript_set_id": r.json()["id"], "seed": 0,
                            "options": {"iterations": 60, "chains": 1}}
    if test is not None:
        body["test_set_id"] = await upload(client, f"test {test[0].name}", test)
    r = await client.post("/api/synthesis", json=body)
    assert r.status_code == 202, r.text
    job = await wait_job(client, r.json()["id"], lambda j: j["status"] in FINAL)
    assert job["status"] == "done", job
    return job


async def test_an_edit_is_rescored_on_the_jobs_conversations(client: httpx.AsyncClient) -> None:
    job = await _job(client, TRAIN, TEST)
    policy = (await client.get(f"/api/policies/{job['result']['policy_id']}")).json()
    doc = policy["document"]
    same = (await client.post(f"/api/synthesis/{job['id']}/rescore", json={"document": doc}))
    assert same.status_code == 200, same.text
    out = same.json()
    assert out["on"] == "test set" and out["n_transcripts"] == len(TEST)
    assert [m["name"] for m in out["metrics"]] == ["next-action accuracy", "free-run alignment"]
    # unchanged: the figures are the job's own, and no conversation changed
    assert [m["before"] for m in out["metrics"]] == [s["synthesized"] for s in job["result"]["scores"]]
    assert all(m["change"] == 0 for m in out["metrics"]) and out["changed"] == []
    # the first rule now says something else: every conversation that starts with it changes
    edited = copy.deepcopy(doc)
    first = rules_of(edited)[0]
    act = next(s for s in first["@do"] if "@act" in s)
    act["@act"] = {"`intent`": "`greeting.nonsense`", "`text`": "`Beep.`"}
    r = await client.post(f"/api/synthesis/{job['id']}/rescore", json={"document": edited})
    out = r.json()
    acc = out["metrics"][0]
    assert acc["after"] < acc["before"] and acc["change"] == pytest.approx(acc["after"] - acc["before"])
    assert out["changed"] and all(t["correct_after"] < t["correct_before"] for t in out["changed"])
    # bad requests say where and why
    r = await client.post(f"/api/synthesis/{job['id']}/rescore", json={"document": {"dmpl": "1.0"}})
    assert r.status_code == 422 and r.json()["errors"]
    r = await client.post("/api/synthesis/999999/rescore", json={"document": doc})
    assert r.status_code == 404
    r = await client.post(f"/api/synthesis/{job['id']}/rescore", json={})
    assert r.status_code == 422


async def test_a_learned_star_policy_lists_its_events(client: httpx.AsyncClient) -> None:
    job = await _job(client, sorted(STAR.glob("*.json")), None)
    doc = (await client.get(f"/api/policies/{job['result']['policy_id']}")).json()["document"]
    text = json.dumps(doc)
    assert '["input", "`query_success`"]' in text and doc["intents"]["query_success"] == []
    out = (await client.post(f"/api/synthesis/{job['id']}/rescore", json={"document": doc})).json()
    assert out["on"] == "training set" and out["n_transcripts"] == 5
