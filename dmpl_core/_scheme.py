"""Fork schemes as the W3C report writes them (§6.2, §10.1): the plain object or an expression.

A scheme is either the plain object of §6.2 (``{"depth": 3}``: keys taken as written) or a
dictionary *expression* as the DMS compiler writes it (``{"`depth`": 1, "`model`": [...]}``),
evaluated when the fork is reached. The expression form whose value is known when the document is
loaded (literals, backticked keys, ``[""…]`` lists) is checked and compiled like the plain object;
any other is evaluated at the fork, where a bad value is a ``type_error``.
"""

from __future__ import annotations

from typing import Any

from ._validation_names import is_literal

NOT_CONSTANT = object()


def is_expression(scheme: Any) -> bool:
    """True for a scheme written as an expression rather than as the plain object of §6.2."""
    if type(scheme) is dict:
        return any(type(k) is str and is_literal(k) for k in scheme)
    return type(scheme) in (str, list)


def constant_value(node: Any) -> Any:
    """The value of an expression built only from literals (``NOT_CONSTANT`` otherwise).

    Enough for what the DMS compiler writes in a scheme: numbers, booleans, null, backticked
    strings, dictionaries with backticked keys and ``["", …]`` list constructors (with ``-n``
    written as ``["-", n]``)."""
    t = type(node)
    if node is None or t in (bool, int, float):
        return node
    if t is str:
        return node[1:-1] if is_literal(node) else NOT_CONSTANT
    if t is dict:
        out: dict[str, Any] = {}
        for k, v in node.items():
            if type(k) is not str or not is_literal(k):
                return NOT_CONSTANT
            value = constant_value(v)
            if value is NOT_CONSTANT:
                return NOT_CONSTANT
            out[k[1:-1]] = value
        return out
    if t is list and node:
        head = node[0]
        items = [constant_value(a) for a in node[1:]]
        if any(v is NOT_CONSTANT for v in items):
            return NOT_CONSTANT
        if head in ("", "``"):
            return items
        if head in ("-", "`-`") and len(items) == 1 and type(items[0]) in (int, float):
            return -items[0]
    return NOT_CONSTANT


def model_preferences(model: list[Any]) -> list[dict[str, Any]]:
    """A fork's ``model`` (``[[s1, s2], …]``, each ``s1`` preferred) as §6.4 preferences."""
    return [{"prefer": pair[0], "over": pair[1]} for pair in model]


class SchemeProblems:
    """Collects what the scheme checker finds, for a scheme evaluated at run time."""

    def __init__(self) -> None:
        self.messages: list[str] = []

    def error(self, pointer: str, message: str, suggestion: str | None = None,
              code: str = "invalid") -> None:
        self.messages.append(message)
