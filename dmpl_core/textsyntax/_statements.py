"""The DMPL statements that text statements compile to (shared by compiler and formatter)."""

from __future__ import annotations

from typing import Any

_INTENT = ["get", "`intent`", "_input"]
_TEXT = ["get", "`text`", "_input"]


def set_statement(name: str, value: Any) -> dict[str, Any]:
    """``name <- value``."""
    return {"@set": f"`{name}`", "val": value}


def sense_statement(name: str) -> dict[str, Any]:
    """``sense name``: wait for an input; store its intent, or its text when it has none.

    ``||`` would store ``true`` (DMPL's logic yields booleans, §2.5), so a greedy fork picks.
    """
    return {
        "await": ["input"],
        "@fork": [
            {"if": ["!=", _INTENT, None], **set_statement(name, _INTENT)},
            set_statement(name, _TEXT),
        ],
    }


def sensed_name(stmt: Any) -> str | None:
    """The variable of a statement made by :func:`sense_statement`, else None."""
    if not isinstance(stmt, dict) or set(stmt) - {"if"} != {"await", "@fork"}:
        return None
    branches = stmt["@fork"]
    if not (isinstance(branches, list) and len(branches) == 2):
        return None
    target = branches[1].get("@set") if isinstance(branches[1], dict) else None
    if not (isinstance(target, str) and len(target) >= 2 and target[0] == target[-1] == "`"):
        return None
    name = target[1:-1]
    expected = sense_statement(name)
    return name if _same(expected, {k: v for k, v in stmt.items() if k != "if"}) else None


def mergeable(stmt: dict[str, Any]) -> bool:
    """A condition can join ``stmt`` itself: it has none, and it is not an if-chain."""
    return "if" not in stmt and set(stmt) != {"@fork"}


def merge_await(cond: Any, stmt: dict[str, Any]) -> dict[str, Any]:
    """``await cond then stmt``; a statement with its own if or await is guarded in a ``@do``
    (an ``if`` is checked before the ``await``, §3.2, so it cannot simply be joined)."""
    if not mergeable(stmt) or "await" in stmt:
        return {"await": cond, "@do": [stmt]}
    return {"await": cond, **stmt}


def merge_if(cond: Any, stmt: dict[str, Any]) -> dict[str, Any]:
    """``if cond then stmt``: the condition joins the statement, or guards it in a ``@do``."""
    if not mergeable(stmt):
        return {"if": cond, "@do": [stmt]}
    return {"if": cond, **stmt}


def _same(a: Any, b: Any) -> bool:
    """JSON equality that tells ``true`` from ``1`` and ``1`` from ``1.0``."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


same_json = _same
