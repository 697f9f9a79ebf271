"""The JSON Schema (draft 2020-12) of DMPL programs, shipped for editors and tools."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

SCHEMA_PATH: Path = Path(__file__).with_name("dmpl.schema.json")


@cache
def _load() -> str:
    return SCHEMA_PATH.read_text(encoding="utf-8")


def load_schema() -> dict[str, Any]:
    """A fresh copy of the schema as a dict."""
    schema: dict[str, Any] = json.loads(_load())
    return schema


__all__ = ["SCHEMA_PATH", "load_schema"]
