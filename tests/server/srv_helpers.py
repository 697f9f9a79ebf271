"""Helpers shared by the server tests."""

from __future__ import annotations

from typing import Any

import httpx

TOKEN = "test-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


async def make_policy(client: httpx.AsyncClient, document: dict[str, Any],
                      name: str | None = None, public: bool = False) -> int:
    r = await client.post("/api/policies", json={"name": name or document.get("name", "p"),
                                                 "document": document, "public": public})
    assert r.status_code == 201, r.text
    pid: int = r.json()["id"]
    return pid


async def make_session(client: httpx.AsyncClient, policy_id: int, **extra: Any) -> dict[str, Any]:
    r = await client.post("/api/sessions", json={"policy_id": policy_id, "seed": 0, **extra})
    assert r.status_code == 201, r.text
    out: dict[str, Any] = r.json()
    return out


def acts(events: list[dict[str, Any]]) -> list[Any]:
    return [e["payload"] for e in events if e["type"] == "act"]


def check_log(log: list[dict[str, Any]]) -> dict[int, str]:
    """Assert the log's accounting; return each input's outcome by input id.

    Entries are numbered 1..N; every input has exactly one closing ``turn`` entry and
    nothing of another input in between; inputs run in id order; act seqs strictly
    increase; a seq is cancelled at most once and only after it was emitted.
    """
    assert [e["id"] for e in log] == list(range(1, len(log) + 1))
    outcomes: dict[int, str] = {}
    current: int | None = None
    emitted: set[int] = set()
    cancelled: set[int] = set()
    last_seq = 0
    last_input = 0
    for e in log:
        if e["type"] == "input":
            assert current is None, f"input {e['input_id']} began inside input {current}"
            assert e["input_id"] > last_input, "inputs out of order"
            current = last_input = e["input_id"]
        elif e["type"] == "turn":
            assert e.get("input_id") == current
            if current is not None:
                assert current not in outcomes
                outcomes[current] = e["outcome"]
            current = None
        elif e["type"] == "act":
            assert e["seq"] > last_seq, f"act seq {e['seq']} after {last_seq}"
            last_seq = e["seq"]
            emitted.add(e["seq"])
        elif e["type"] == "cancelled":
            seqs = set(e["seqs"])
            assert seqs <= emitted and not seqs & cancelled
            cancelled |= seqs
        if e["type"] not in ("input", "turn", "start", "ack", "recovered"):
            assert e.get("input_id") == current or (current is None and e.get("input_id") is None)
    assert current is None, f"input {current} has no closing turn entry"
    return outcomes
