"""The text syntax over HTTP: /api/compile and /api/format, and their bad inputs."""

from __future__ import annotations

from typing import Any

import httpx
import pytest
from srv_policies import ECHO

from dmpl_core.textsyntax import compile_text

pytestmark = pytest.mark.anyio

TINY = """Plan depth 1

Initialize
  c <- 0
end Initialize

Utility (c == 1)
  reward +1
end Utility

Action
  c <- 1
end Action
"""


async def test_compile_then_format_round_trips(client: httpx.AsyncClient) -> None:
    r = await client.post("/api/compile", json={"text": TINY, "source": "tiny.dmpl"})
    assert r.status_code == 200, r.text
    document = r.json()["document"]
    assert document == compile_text(TINY) and document["fluents"] == {"c": 0}
    r = await client.post("/api/format", json={"document": document})
    assert r.status_code == 200, r.text
    text = r.json()["text"]
    assert "Utility (c == 1)" in text
    again = await client.post("/api/compile", json={"text": text})
    assert again.json()["document"] == document


async def test_compile_error_has_line_and_column(client: httpx.AsyncClient) -> None:
    broken = TINY.replace("c == 1", "c = 1")
    r = await client.post("/api/compile", json={"text": broken, "source": "tiny.dmpl"})
    assert r.status_code == 422
    (err,) = r.json()["errors"]
    assert (err["line"], err["column"], err["code"], err["pointer"]) == (7, 12, "text_syntax", "")
    assert "'=' is not an operator" in err["message"]


async def test_format_refuses_what_has_no_text_form(client: httpx.AsyncClient) -> None:
    r = await client.post("/api/format", json={"document": ECHO})
    assert r.status_code == 422
    err = r.json()["errors"][0]
    assert err["code"] == "not_text_syntax" and err["pointer"] == "/main"
    r = await client.post("/api/format", json={"document": {"dmpl": "1.0", "main": {"@akt": 1}}})
    assert r.status_code == 422 and r.json()["errors"][0]["pointer"].startswith("/main")


@pytest.mark.parametrize("body", [{}, {"text": 3}, {"text": "x", "extra": 1}])
async def test_compile_bad_bodies(client: httpx.AsyncClient, body: dict[str, Any]) -> None:
    r = await client.post("/api/compile", json=body)
    assert r.status_code == 422 and r.json()["errors"][0]["message"]


async def test_sizes_and_auth(running: Any) -> None:
    async with running(max_document_bytes=100) as (_app, c):
        r = await c.post("/api/compile", json={"text": TINY})
        assert r.status_code == 413 and r.json()["errors"][0]["pointer"] == "/text"
        r = await c.post("/api/format", json={"document": {**ECHO, "description": "x" * 200}})
        assert r.status_code == 413
        r = await c.post("/api/compile", json={"text": TINY}, headers={"Authorization": ""})
        assert r.status_code == 401


DMS = 'component "lib" {\n  pop 1\n}\n'
GAME = 'act "Guess!"\ninput -> response {\n  response == "7" {\n    pop true\n  }\n}\n'


async def test_dms_compiles_and_formats_back(client: httpx.AsyncClient) -> None:
    r = await client.post("/api/compile", json={"text": GAME, "syntax": "dms"})
    assert r.status_code == 200, r.text
    document = r.json()["document"]
    assert document["main"]["@do"][1]["await"] == ["input"]
    r = await client.post("/api/format", json={"document": document, "syntax": "dms"})
    assert r.status_code == 200, r.text
    assert r.json()["text"] == GAME


async def test_dms_errors_and_what_does_not_fit(client: httpx.AsyncClient) -> None:
    r = await client.post("/api/compile", json={"text": "act (1\n", "syntax": "dms",
                                                "source": "bot.dms"})
    assert r.status_code == 422
    (err,) = r.json()["errors"]
    assert (err["line"], err["column"], err["code"]) == (2, 1, "text_syntax")
    assert "expected ')'" in err["message"]
    doc = {"dmpl": "1.0", "fluents": {"x": 1}, "main": {"@act": "x"}}
    r = await client.post("/api/format", json={"document": doc, "syntax": "dms"})
    assert r.status_code == 422
    err = r.json()["errors"][0]
    assert (err["code"], err["pointer"]) == ("not_dms", "/fluents")
    r = await client.post("/api/compile", json={"text": "x", "syntax": "python"})
    assert r.status_code == 422
