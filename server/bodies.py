"""The one JSON body parser of the API: what every route reads a JSON body with.

Starlette's ``request.json()`` is ``json.loads`` as it comes: it takes invalid UTF-8
(``surrogatepass``), lone surrogates (``"\\ud800"``), ``NaN`` and ``Infinity``, and
raises ``RecursionError`` or ``ValueError`` (past 4 300 digits) that FastAPI answers
400, or that a route reading the body itself lets through as a 500. Here every problem
is a ``json.JSONDecodeError`` (``BodyError``) with where it is: FastAPI turns it into a
request validation error, and ``server.errors`` into the one ``malformed_json`` shape,
or ``invalid`` with a JSON Pointer for a value that parses but that no JSON text, SQLite
or PostgreSQL can hold (a lone surrogate, U+0000, a NaN or an infinity).

The common body costs two ``bytes.count`` and three substring tests on top of
``json.loads``; the exact checks run only when those say they may find something.
"""

from __future__ import annotations

import json
import math
import re
import sys
from typing import Any

__all__ = ["MAX_DEPTH", "BodyError", "may_hold_unkeepable", "parse_json", "unkeepable"]

MAX_DEPTH = 256
"""Arrays and objects nested deeper than this are refused before parsing. Documents are
limited to 100 levels by the validator, which says where; this bound is above that, so
the validator's message is the one a deep document gets, and below what the parser and
the encoders can recurse through."""

_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_SURROGATE_ESCAPE = re.compile(rb"\\u[dD][89a-fA-F]")


class BodyError(json.JSONDecodeError):
    """A body that is not JSON the API takes. ``pointer`` is set (and ``code`` is
    ``invalid``) when the text parses but a value in it cannot be kept."""

    def __init__(self, msg: str, doc: str, pos: int, *, pointer: str | None = None) -> None:
        super().__init__(msg, doc, pos)
        self.pointer = pointer
        self.code = "malformed_json" if pointer is None else "invalid"


def _depth_over(body: bytes, limit: int) -> int | None:
    """The byte offset where nesting first passes ``limit``, or None."""
    if body.count(b"[") + body.count(b"{") <= limit:
        return None  # cannot be deeper than it has brackets
    import numpy as np  # (only for a body with many brackets: not at the server's start)

    # Blank out strings (same length, so offsets hold), then a running sum of +1/−1.
    blanked = _STRING.sub(lambda m: b" " * len(m.group()), body)
    raw = np.frombuffer(blanked, dtype=np.uint8)
    steps = np.zeros(raw.shape, dtype=np.int32)
    steps[(raw == ord("[")) | (raw == ord("{"))] = 1
    steps[(raw == ord("]")) | (raw == ord("}"))] = -1
    depth = np.cumsum(steps)
    over = np.flatnonzero(depth > limit)
    return int(over[0]) if over.size else None


def _escape(key: str) -> str:
    return key.replace("~", "~0").replace("/", "~1")


def may_hold_unkeepable(raw: bytes) -> bool:
    """Whether JSON (or any UTF-8 text) ``raw`` may hold a value ``unkeepable`` finds: a cheap
    look at the bytes, so that only those that may are walked."""
    return (b"\\u0000" in raw or b"\x00" in raw or b"NaN" in raw or b"Infinity" in raw
            or _SURROGATE_ESCAPE.search(raw) is not None)


def unkeepable(value: Any, pointer: str = "") -> tuple[str, str] | None:
    """``(pointer, why)`` of the first value that no JSON text, SQLite or PostgreSQL can hold
    (a lone surrogate, U+0000, a NaN or an infinity), depth first; None when there is none."""
    stack: list[tuple[Any, str]] = [(value, pointer)]
    while stack:
        v, ptr = stack.pop()
        t = type(v)
        if t is str:
            why = _bad_string(v)
            if why:
                return ptr, why
        elif t is float:
            if not math.isfinite(v):
                return ptr, "NaN and infinities are not JSON numbers"
        elif t is list:
            stack.extend((x, f"{ptr}/{i}") for i, x in reversed(list(enumerate(v))))
        elif t is dict:
            items = list(v.items())
            for k, x in reversed(items):
                child = f"{ptr}/{_escape(k)}"
                why = _bad_string(k)
                if why:
                    return child, f"the key {why[0].lower()}{why[1:]}"
                stack.append((x, child))
    return None


def _bad_string(s: str) -> str | None:
    if "\x00" in s:
        return "U+0000 (NUL) is not allowed in text"
    try:
        s.encode("utf-8")
    except UnicodeEncodeError as exc:
        return (f"lone surrogate \\u{ord(s[exc.start]):04x} at character {exc.start}: not a "
                "Unicode character (send a pair, or the character itself)")
    return None


def parse_json(body: bytes) -> Any:
    """The value of a JSON body (UTF-8, RFC 8259), or ``BodyError`` saying where and why."""
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as exc:
        head = body[: exc.start].decode("utf-8", "replace")
        raise BodyError(f"invalid UTF-8 (byte 0x{body[exc.start]:02x})", head + "\ufffd",
                        len(head)) from None
    deep = _depth_over(body, MAX_DEPTH)
    if deep is not None:
        head = body[:deep].decode("utf-8", "replace")
        raise BodyError(f"nested deeper than {MAX_DEPTH} levels", text, len(head))
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise BodyError(exc.msg, exc.doc, exc.pos) from None
    except RecursionError:  # a backstop: the depth check above should have caught it
        raise BodyError(f"nested deeper than {MAX_DEPTH} levels", text, 0) from None
    except ValueError:  # an integer past sys.get_int_max_str_digits()
        digits = sys.get_int_max_str_digits()
        found = re.search(rf"\d{{{digits + 1},}}", text)
        raise BodyError(f"a number with more than {digits} digits", text,
                        found.start() if found else 0) from None
    if may_hold_unkeepable(body):
        bad = unkeepable(value)
        if bad is not None:
            pointer, why = bad
            raise BodyError(why, text, 0, pointer=pointer)
    return value
