"""What the NLU understood travels with the turn: in the response and on the stored input."""

from __future__ import annotations

from typing import Any

import httpx
import pytest
from srv_helpers import check_log, make_policy

pytestmark = pytest.mark.anyio

SIZES: dict[str, Any] = {
    "dmpl": "1.0",
    "name": "sizes",
    "intents": {"size.large": ["large", "a large one"], "size.small": ["small", "a small one"]},
    "main": {"@do": [{"@act": "`Which size?`"},
                     {"await": ["input"], "@act": ["get", "`intent`", "_input"]}]},
}


async def test_each_text_turn_reports_intent_confidence_and_runner_up(
        client: httpx.AsyncClient) -> None:
    pid = await make_policy(client, SIZES)
    s = (await client.post("/api/sessions", json={"policy_id": pid, "seed": 0})).json()
    r = (await client.post(f"/api/sessions/{s['id']}/input",
                           json={"text": "a large one please"})).json()
    nlu = r["understood"]
    assert nlu["intent"] == "size.large" and nlu["best"] == "size.large"
    assert 0.3 <= nlu["confidence"] < 1.0 and nlu["exact"] is False and nlu["threshold"] == 0.3
    assert nlu["runner_up"]["intent"] == "size.small"
    assert 0.0 <= nlu["runner_up"]["confidence"] < nlu["confidence"]
    assert [e["type"] for e in r["events"]] == ["act", "act"]  # the events stay the effects
    exact = (await client.post(f"/api/sessions/{s['id']}/input", json={"text": "Small"})).json()
    assert (exact["understood"]["intent"], exact["understood"]["confidence"],
            exact["understood"]["exact"], exact["understood"]["runner_up"]) == (
                "size.small", 1.0, True, None)
    given = (await client.post(f"/api/sessions/{s['id']}/input",
                               json={"intent": "size.large"})).json()
    assert given["understood"] is None  # the client named the intent: nothing was read
    log = (await client.get(f"/api/sessions/{s['id']}/events")).json()["events"]
    check_log(log)
    inputs = [e for e in log if e["type"] == "input"]
    assert [e["input_id"] for e in inputs] == [r["input_id"], exact["input_id"], given["input_id"]]
    assert inputs[0]["understood"] == nlu and inputs[0]["text"] == "a large one please"
    assert inputs[1]["understood"] == exact["understood"]
    assert "understood" not in inputs[2]
