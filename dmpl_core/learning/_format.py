"""JSON text that keeps short lists and objects on one line, so points read as [[x, u], ...]."""

from __future__ import annotations

import json
from typing import Any

_WIDTH = 88


def dumps_readable(value: Any, indent: int = 2) -> str:
    """``value`` as indented JSON, each container inline when it fits in the line width."""
    return _dump(value, 0, indent)


def _dump(value: Any, depth: int, indent: int) -> str:
    flat = json.dumps(value, ensure_ascii=False)
    if not isinstance(value, dict | list) or not value or len(flat) + depth * indent <= _WIDTH:
        return flat
    pad = " " * (indent * (depth + 1))
    if isinstance(value, list):
        items = [pad + _dump(v, depth + 1, indent) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + " " * (indent * depth) + "]"
    items = [
        f"{pad}{json.dumps(k, ensure_ascii=False)}: {_dump(v, depth + 1, indent)}"
        for k, v in value.items()
    ]
    return "{\n" + ",\n".join(items) + "\n" + " " * (indent * depth) + "}"
