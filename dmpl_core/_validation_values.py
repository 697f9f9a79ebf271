"""How validation messages name JSON values."""

from __future__ import annotations

from typing import Any


def describe(value: Any) -> str:
    """A JSON type name for messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return f"a Python {type(value).__name__}"


def json_repr(val: Any) -> str:
    """A short JSON-ish rendering of a value for messages."""
    if val is None:
        return "null"
    if isinstance(val, bool):
        return "true" if val else "false"
    if isinstance(val, str):
        return f'"{val}"' if len(val) <= 40 else "a string"
    if isinstance(val, int | float):
        return repr(val)
    return describe(val)
