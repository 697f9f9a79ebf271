"""Tokens of DMS (the W3C Dialogue Manager Script): free-form, ``//`` comments, no separators."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from dmpl_core.errors import TextSyntaxError

NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NUMBER_RE = re.compile(r"(?:[0-9]+(?:\.[0-9]+)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_STRING_RE = re.compile(r'"((?:[^"\\\n]|\\.)*)"')
_SPACE_RE = re.compile(r"(?:\s+|//[^\n]*)+")
# Longest first: "++" before "+", "->" before "-", "<=" before "<".
_OPS = ("->", "++", "<=", ">=", "==", "!=", "||", "&&", "+", "-", "*", "/", "%", "<", ">", "!",
        "=", "(", ")", "[", "]", "{", "}", ",", ":", "#")
_DIGITS = frozenset("0123456789")
_NAME_START = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ_")
_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "b": "\b", "f": "\f", '"': '"', "\\": "\\",
            "/": "/"}


@dataclass(frozen=True)
class Token:
    """One token. ``spaced``: whitespace (or a comment) comes right before it, which matters
    for ``f(x)`` (a call) against ``f (x)``, as in the W3C grammar. ``note``: the comment lines
    on their own lines right before it (the statement it starts keeps them as its ``note``)."""

    kind: str  # NAME | NUMBER | STRING | OP | EOF
    value: object
    line: int
    column: int
    text: str
    spaced: bool
    note: str | None = None


def _number(lexeme: str, line: int, col: int, source: str) -> int | float:
    try:
        number: int | float = (float(lexeme) if any(c in lexeme for c in ".eE")
                               else int(lexeme))
    except ValueError:  # more digits than Python reads
        number = math.inf
    if (isinstance(number, float) and not math.isfinite(number)) or (
            isinstance(number, int) and number.bit_length() > 4096):
        raise TextSyntaxError("this number is too large", line, col, lexeme[:40], source)
    return number


def _unescape(body: str, line: int, col: int, source: str) -> str:
    out: list[str] = []
    i = 0
    while i < len(body):
        ch = body[i]
        if ch != "\\":
            out.append(ch)
            i += 1
            continue
        nxt = body[i + 1]
        if nxt == "u":
            digits = body[i + 2:i + 6]
            if not re.fullmatch(r"[0-9a-fA-F]{4}", digits):
                raise TextSyntaxError("\\u needs four hexadecimal digits", line, col + i + 1,
                                      body[i:i + 6], source)
            out.append(chr(int(digits, 16)))
            i += 6
            continue
        if nxt not in _ESCAPES:
            raise TextSyntaxError(f"unknown escape \\{nxt} in a string", line, col + i + 1,
                                  body[i:i + 2], source)
        out.append(_ESCAPES[nxt])
        i += 2
    return "".join(out)


def _own_line_comments(text: str, pos: int, chunk: str) -> str | None:
    """The comments of ``chunk`` (the space before a token at ``pos + len(chunk)``) that stand
    on their own lines, up to the token; a comment after code on its line is left out. Blank
    lines between comments are kept as empty lines."""
    lines = chunk.split("\n")
    # the first piece continues the line of the code before it, unless this is the file's start
    first_own = pos == 0 or text[pos - 1] == "\n"
    out: list[str] = []
    for i, piece in enumerate(lines[:-1] if len(lines) > 1 else []):
        stripped = piece.strip()
        if i == 0 and not first_own:
            continue
        if stripped.startswith("//"):
            body = stripped[2:]
            out.append(body[1:] if body.startswith(" ") else body)
        elif out:
            out.append("")
    while out and out[-1] == "":
        out.pop()
    while out and out[0] == "":
        out.pop(0)
    return "\n".join(out) if out else None


def tokenize(text: str, source: str = "<dms>") -> list[Token]:
    """Split DMS text into tokens; raises ``TextSyntaxError`` with line and column."""
    tokens: list[Token] = []
    pos, line, line_start = 0, 1, 0
    spaced = True
    n = len(text)
    while True:
        note = None
        m = _SPACE_RE.match(text, pos)
        if m:
            chunk = m.group(0)
            note = _own_line_comments(text, pos, chunk)
            newlines = chunk.count("\n")
            if newlines:
                line += newlines
                line_start = pos + chunk.rindex("\n") + 1
            pos = m.end()
            spaced = True
        if pos >= n:
            tokens.append(Token("EOF", None, line, pos - line_start + 1, "", spaced, note))
            return tokens
        col = pos - line_start + 1
        ch = text[pos]
        if ch == '"':
            m = _STRING_RE.match(text, pos)
            if not m:
                end = text.find("\n", pos)
                raise TextSyntaxError("this string has no closing quote on its line", line, col,
                                      text[pos:end if end >= 0 else n][:40], source)
            value = _unescape(m.group(1), line, col + 1, source)
            tokens.append(Token("STRING", value, line, col, m.group(0), spaced, note))
            pos = m.end()
        elif ch in _DIGITS or (ch == "." and text[pos + 1:pos + 2] in _DIGITS and pos + 1 < n):
            m = _NUMBER_RE.match(text, pos)
            if not m or (m.end() < n and (text[m.end()] == "." or text[m.end()].isalpha()
                                          or text[m.end()] == "_")):
                end = pos
                while end < n and (text[end].isalnum() or text[end] in "._"):
                    end += 1
                raise TextSyntaxError("this is not a number", line, col, text[pos:end], source)
            lexeme = m.group(0)
            number = _number(lexeme, line, col, source)
            tokens.append(Token("NUMBER", number, line, col, lexeme, spaced, note))
            pos = m.end()
        elif ch in _NAME_START:
            m = NAME_RE.match(text, pos)
            assert m
            tokens.append(Token("NAME", m.group(0), line, col, m.group(0), spaced, note))
            pos = m.end()
        else:
            op = next((o for o in _OPS if text.startswith(o, pos)), None)
            if op is None:
                raise TextSyntaxError(f"unexpected character {ch!r}", line, col, ch, source)
            tokens.append(Token("OP", op, line, col, op, spaced, note))
            pos += len(op)
        spaced = False
