"""Free-form JSON that the service stores (a test's acts, a transcript's meta): the limits a
document has, checked on write, and a check that a read path runs on a row already stored.

A value nested deeper than a document may be (``MAX_STORED_DEPTH``, the validator's limit) is
refused on write with its pointer; a row stored before these checks, or written by other means,
is recognised on read and reported, never passed to the serialiser that would fail on it.
"""

from __future__ import annotations

import json
import math
from typing import Any

from server.errors import ApiError

MAX_STORED_DEPTH = 100  # as documents (dmpl_core's validator: statements and expressions)


def _token(key: Any) -> str:
    return str(key).replace("~", "~0").replace("/", "~1")


def problem(value: Any, pointer: str = "", max_depth: int = MAX_STORED_DEPTH,
            ) -> tuple[str, str] | None:
    """``(pointer, reason)`` of the first place where ``value`` is not storable JSON: nested
    deeper than ``max_depth``, a non-finite number, a non-string key or a non-JSON type.
    Iterative, so no depth can make it fail itself."""
    todo: list[tuple[Any, str, int]] = [(value, pointer, 0)]
    while todo:
        v, where, depth = todo.pop()
        t = type(v)
        if t is list or t is dict:
            if depth >= max_depth:
                return where, f"nested more than {max_depth} levels deep"
            if t is list:
                todo.extend((x, f"{where}/{i}", depth + 1) for i, x in enumerate(v))
            else:
                for k, x in v.items():
                    if type(k) is not str:
                        return where, "an object key is not a string"
                    todo.append((x, f"{where}/{_token(k)}", depth + 1))
        elif t is float:
            if not math.isfinite(v):
                return where, "NaN and infinities are not JSON numbers"
        elif not (v is None or t is str or t is bool or t is int):
            return where, f"{t.__name__} is not a JSON value"
    return None


def check(value: Any, pointer: str, max_bytes: int) -> None:
    """422 with the pointer for a value that ``problem`` finds; 413 past ``max_bytes`` of JSON."""
    found = problem(value, pointer)
    if found is not None:
        where, reason = found
        deep = reason.startswith("nested")
        raise ApiError(422, f"{reason} (as a document may be)" if deep else reason,
                       code="too_deep" if deep else "invalid", pointer=where)
    size = len(json.dumps(value, ensure_ascii=False, separators=(",", ":")).encode())
    if size > max_bytes:
        raise ApiError(413, f"{pointer or 'the value'} is {size} bytes of JSON, over the limit "
                       f"of {max_bytes}", code="too_large", pointer=pointer)


__all__ = ["MAX_STORED_DEPTH", "check", "problem"]
