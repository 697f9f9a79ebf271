"""Tokens of the appendix A text syntax (line-based; newlines end statements)."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass

from dmpl_core.errors import TextSyntaxError

# A name is words joined by "." or "-" (XML NCName-like, as appendix A's `str`):
# question.cake-type, known_cake-type. A joined word must start with a letter or
# "_", so `a-1` is a subtraction and `a-b` is one name (checked by the compiler).
NAME_RE = re.compile(r"[^\W\d]\w*(?:[.\-][^\W\d]\w*)*")
_NUMBER_RE = re.compile(r"(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_STRING_RE = re.compile(r'"(?:[^"\\\n]|\\.)*"')
_OPS = ("<-", "==", "!=", "<=", ">=", "||", "&&", "//", "<", ">", "|", "!", "+", "-", "*",
        "/", "%", "(", ")", "[", "]", "{", "}", ",", ":", "=")
# The dissertation's typeset symbols and their ASCII spellings.
_UNICODE = {"←": ("OP", "<-"), "−": ("OP", "-"), "≠": ("OP", "!="), "≤": ("OP", "<="),
            "≥": ("OP", ">="), "×": ("OP", "*"), "÷": ("OP", "/"), "⊥": ("NAME", "null"),
            "¬": ("NAME", "not"), "∧": ("NAME", "and"), "∨": ("NAME", "or")}
_COMMENT_STARTS = ("#", "▷")
_OPEN = "([{"
_CLOSE = ")]}"


@dataclass(frozen=True)
class Token:
    """One token; ``value`` is normalised, ``text`` is what the writer typed."""

    kind: str  # NAME | NUMBER | STRING | OP | NEWLINE | EOF
    value: object
    line: int
    column: int
    text: str


def _number(lexeme: str, line: int, col: int, source: str) -> int | float:
    try:
        if lexeme.isascii() and lexeme.isdigit():
            return int(lexeme)
        value = float(lexeme)
    except ValueError as exc:  # e.g. more digits than Python converts
        raise TextSyntaxError(f"number cannot be read ({exc})", line, col, lexeme[:40],
                              source) from None
    if value in (float("inf"), float("-inf")):
        raise TextSyntaxError("number is too large", line, col, lexeme[:40], source)
    return value


def _string(lexeme: str, line: int, col: int, source: str) -> str:
    try:
        value = json.loads(lexeme, strict=False)
    except json.JSONDecodeError as exc:
        raise TextSyntaxError(f"bad escape in string ({exc.msg})", line, col, lexeme[:40],
                              source) from None
    assert isinstance(value, str)
    return value


def _close(opened: list[Token], tok: Token, source: str) -> None:
    if not opened:
        raise TextSyntaxError(f"{tok.text!r} closes nothing", tok.line, tok.column, tok.text,
                              source)
    top = opened.pop()
    if _OPEN.index(str(top.value)) != _CLOSE.index(str(tok.value)):
        raise TextSyntaxError(f"{tok.text!r} does not match {top.text!r} opened at line "
                              f"{top.line}, column {top.column}", tok.line, tok.column,
                              tok.text, source)


def tokenize(text: str, source: str = "<text>") -> list[Token]:
    """Split ``text`` into tokens; NEWLINE is suppressed inside brackets."""
    tokens: list[Token] = []
    opened: list[Token] = []  # unclosed brackets, innermost last
    line, line_start, i, n = 1, 0, 0, len(text)

    def add(kind: str, value: object, start: int, end: int) -> None:
        tokens.append(Token(kind, value, line, start - line_start + 1, text[start:end]))

    while i < n:
        ch = text[i]
        col = i - line_start + 1
        if ch == "\n":
            if not opened and tokens and tokens[-1].kind != "NEWLINE":
                add("NEWLINE", "\n", i, i + 1)
            i += 1
            line, line_start = line + 1, i
            continue
        if ch in " \t\r\f\v\ufeff":
            i += 1
            continue
        if ch in _COMMENT_STARTS:
            end = text.find("\n", i)
            i = n if end < 0 else end
            continue
        if text.startswith("_|_", i):
            add("NAME", "null", i, i + 3)
            i += 3
            continue
        m = NAME_RE.match(text, i)
        if m:
            add("NAME", m.group(), i, m.end())
            i = m.end()
            continue
        m = _NUMBER_RE.match(text, i)
        if m:
            add("NUMBER", _number(m.group(), line, col, source), i, m.end())
            i = m.end()
            continue
        if ch == '"':
            m = _STRING_RE.match(text, i)
            if not m:
                end = text.find("\n", i)
                rest = text[i: n if end < 0 else end]
                raise TextSyntaxError("unterminated string (a string ends on its own line)",
                                      line, col, rest[:40], source)
            add("STRING", _string(m.group(), line, col, source), i, m.end())
            i = m.end()
            continue
        if ch in _UNICODE:
            kind, value = _UNICODE[ch]
            add(kind, value, i, i + 1)
            i += 1
            continue
        op = next((o for o in _OPS if text.startswith(o, i)), None)
        if op is None:
            raise TextSyntaxError(f"unexpected character {ch!r}", line, col, ch, source)
        add("OP", op, i, i + len(op))
        i += len(op)
        if op in _OPEN:
            opened.append(tokens[-1])
        elif op in _CLOSE:
            _close(opened, tokens[-1], source)
    if opened:
        tok = opened[-1]
        raise TextSyntaxError(f"{tok.text!r} is never closed", tok.line, tok.column, tok.text,
                              source)
    if tokens and tokens[-1].kind != "NEWLINE":
        tokens.append(Token("NEWLINE", "\n", line, n - line_start + 1, ""))
    tokens.append(Token("EOF", None, line, n - line_start + 1, ""))
    return tokens
