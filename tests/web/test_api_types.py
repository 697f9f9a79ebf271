"""The studio's API types are generated from the server's OpenAPI document, and not stale:
``web/src/api/openapi.json`` is what ``dmpl openapi`` prints for the app as it is, and
``web/src/api/schema.ts`` is what openapi-typescript makes of that file. When either test
fails, run ``npm run gen:api`` in web/ and commit both files."""

from __future__ import annotations

import json

import pytest
import studio_tools as _studio

from server.cli import openapi_text

DOCUMENT = _studio.WEB / "src" / "api" / "openapi.json"
FIX = "run `npm run gen:api` in web/ and commit src/api/openapi.json and src/api/schema.ts"


def test_the_committed_document_is_the_apps() -> None:
    committed = DOCUMENT.read_text(encoding="utf-8")
    if committed != openapi_text():
        now = json.loads(openapi_text())
        was = json.loads(committed)
        changed = sorted({*now["paths"], *was["paths"]} - {
            p for p in now["paths"] if now["paths"][p] == was["paths"].get(p)})
        schemas = sorted(k for k in {*now["components"]["schemas"], *was["components"]["schemas"]}
                         if now["components"]["schemas"].get(k) != was["components"]["schemas"].get(k))
        pytest.fail(f"web/src/api/openapi.json is stale (paths {changed}, schemas {schemas}): {FIX}")


def test_the_studios_schema_module_is_generated_from_it() -> None:
    try:
        _studio.npm()
    except _studio.StudioToolMissing as exc:
        pytest.fail(str(exc))
    _studio.ensure_installed()
    done = _studio.run([_studio.npm(), "run", "--silent", "check:api"], timeout=300)
    assert done.returncode == 0, f"web/src/api/schema.ts is stale: {FIX}\n{done.stdout}\n{done.stderr}"
