"""``serve --load`` takes DMS scripts, with their components from NAME.dms beside them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from server._loader import LoadError, read_document

pytestmark = pytest.mark.anyio


async def test_a_dms_script_loads_as_a_policy(running: Any, tmp_path: Path) -> None:
    (tmp_path / "bot.dms").write_text('run "hello" () -> r\nact r\ninput -> x { _ { pop x } }\n')
    (tmp_path / "hello.dms").write_text('pop "hello there"\n')
    async with running(load=[str(tmp_path / "bot.dms")]) as (_app, c):
        (policy,) = (await c.get("/api/policies")).json()
        assert policy["name"] == "bot"
        doc = (await c.get(f"/api/policies/{policy['id']}")).json()["document"]
        assert set(doc["components"]) == {"hello"}
        r = await c.post("/api/sessions", json={"policy_id": policy["id"]})
        assert r.status_code == 201, r.text
        assert [e["payload"] for e in r.json()["events"] if e["type"] == "act"] == ["hello there"]


def test_a_broken_script_names_file_line_and_column(tmp_path: Path) -> None:
    bad = tmp_path / "bad.dms"
    bad.write_text('act "hi"\nfork {\n  if x { act 1 }\n}\n')
    with pytest.raises(LoadError, match=r"bad\.dms:3:3: conditions do not need an 'if'"):
        read_document(bad)
