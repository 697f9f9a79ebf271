"""DMPL expressions and JSON values written back as text-syntax source."""

from __future__ import annotations

import json
import math
from typing import Any

from dmpl_core.textsyntax._names import is_plain_name

ATOM = 9
_INFIX = {"||": (1, "or"), "&&": (2, "and"), "==": (4, "=="), "!=": (4, "!="), "<": (4, "<"),
          "<=": (4, "<="), ">": (4, ">"), ">=": (4, ">="), "|": (4, "|"), "in": (4, "in"),
          "+": (5, "+"), "-": (5, "-"), "*": (6, "*"), "/": (6, "/"), "//": (6, "//"),
          "%": (6, "%")}
_VARIADIC = frozenset(("+", "*", "&&", "||"))
_NOT, _NEG = 3, 7


class Unfit(Exception):
    """Part of a document has no text form; caught and reported by the formatter."""

    def __init__(self, pointer: str, message: str) -> None:
        super().__init__(message)
        self.pointer = pointer
        self.message = message


def number(value: int | float, pointer: str) -> str:
    """A JSON number as the lexer reads it back (ints stay ints, floats stay floats)."""
    if isinstance(value, float):
        if not math.isfinite(value):
            raise Unfit(pointer, f"{value} is not a JSON number")
        return repr(value)
    try:
        return str(value)
    except ValueError:
        raise Unfit(pointer, "integer too long to write out") from None


def string(value: str) -> str:
    return json.dumps(value, ensure_ascii=False)


def literal(value: Any, pointer: str) -> str:
    """A JSON value as written in Initialize (taken as written, not evaluated)."""
    if value is None or isinstance(value, bool):
        return {None: "null", True: "true", False: "false"}[value]
    if isinstance(value, int | float):
        return number(value, pointer)
    if isinstance(value, str):
        return string(value)
    if isinstance(value, list):
        return "[" + ", ".join(literal(v, f"{pointer}/{i}") for i, v in enumerate(value)) + "]"
    if isinstance(value, dict):
        items = (f"{string(str(k))}: {literal(v, f'{pointer}/{_escape(str(k))}')}"
                 for k, v in value.items())
        return "{" + ", ".join(items) + "}"
    raise Unfit(pointer, f"{type(value).__name__} is not a JSON value")


def _escape(key: str) -> str:
    return key.replace("~", "~0").replace("/", "~1")


def is_literal_string(value: Any) -> bool:
    return isinstance(value, str) and len(value) >= 2 and value[0] == value[-1] == "`"


def expression(e: Any, pointer: str) -> str:
    """Text for expression ``e`` at the top level."""
    return _expr(e, pointer)[0]


def _wrap(e: Any, pointer: str, ok: bool) -> str:
    text = _expr(e, pointer)[0]
    return text if ok else f"({text})"


def _prec(e: Any, pointer: str) -> tuple[str, int, str | None]:
    text, prec = _expr(e, pointer)
    head = e[0] if isinstance(e, list) and e and isinstance(e[0], str) else None
    return text, prec, head


def _expr(e: Any, pointer: str) -> tuple[str, int]:
    if e is None or isinstance(e, bool | int | float):
        return literal(e, pointer), ATOM
    if isinstance(e, str):
        if is_literal_string(e):
            return string(e[1:-1]), ATOM
        if is_plain_name(e) and e != "input":
            return e, ATOM
        raise Unfit(pointer, f"the symbol {e!r} cannot be written as a name")
    if isinstance(e, dict):
        raise Unfit(pointer, "dictionary expressions have no text form (use a fluent instead)")
    if not isinstance(e, list) or not e:
        raise Unfit(pointer, "[] is not an expression (the empty list is [\"\"])")
    head, args = e[0], e[1:]
    ptrs = [f"{pointer}/{i + 1}" for i in range(len(args))]
    if head == "":
        return "[" + ", ".join(expression(a, p) for a, p in zip(args, ptrs, strict=True)) + "]", ATOM
    if head == "!" and len(args) == 1:
        text, prec, _ = _prec(args[0], ptrs[0])
        return "not " + (text if prec >= _NOT else f"({text})"), _NOT
    if head == "-" and len(args) == 1:
        return _negation(args[0], ptrs[0]), _NEG
    if isinstance(head, str) and head in _INFIX:
        return _infix(head, args, ptrs, pointer)
    if isinstance(head, str) and (is_plain_name(head) or head == "return"):
        return f"{head}(" + ", ".join(expression(a, p) for a, p in zip(args, ptrs, strict=True)) + ")", ATOM
    raise Unfit(f"{pointer}/0", f"the operator {head!r} with {len(args)} argument(s) "
                "has no text form")


def _negation(arg: Any, pointer: str) -> str:
    text, prec, _ = _prec(arg, pointer)
    if isinstance(arg, int | float) and not isinstance(arg, bool):
        return f"-({text})"  # `-5` would read back as the number -5
    if prec < _NEG:
        return f"-({text})"
    return f"- {text}" if text.startswith("-") else f"-{text}"


def _infix(op: str, args: list[Any], ptrs: list[str], pointer: str) -> tuple[str, int]:
    prec, word = _INFIX[op]
    variadic = op in _VARIADIC
    if len(args) < 2 or (len(args) > 2 and not variadic):
        raise Unfit(pointer, f"{op!r} with {len(args)} argument(s) has no text form")
    comparison = prec == 4
    parts: list[str] = []
    for i, (a, p) in enumerate(zip(args, ptrs, strict=True)):
        text, aprec, head = _prec(a, p)
        if comparison:
            ok = aprec > prec
        elif i == 0:
            # a same-operator left operand would merge into this one: `(a + b) + c`
            ok = aprec >= prec and not (variadic and head == op and aprec == prec)
        else:
            ok = aprec > prec
        parts.append(text if ok else f"({text})")
    return f" {word} ".join(parts), prec
