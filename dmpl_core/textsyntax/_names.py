"""Reserved words and built-in names of the text syntax."""

from __future__ import annotations

from dmpl_core.operators import BUILTIN_NAMES, READ_ONLY_SYMBOLS
from dmpl_core.textsyntax._lexer import NAME_RE

BLOCKS = ("Name", "Description", "Initialize", "Intent", "Utility", "Action", "Function", "Plan")
STATEMENT_WORDS = ("say", "sense", "await", "if", "then", "else", "end", "return", "reward")
VALUE_WORDS = ("true", "false", "null")
OPERATOR_WORDS = ("and", "or", "not", "in")
RESERVED = frozenset(BLOCKS + STATEMENT_WORDS + VALUE_WORDS + OPERATOR_WORDS)

# Built-in operators whose names are identifiers (semantics §2.6) and read-only symbols (§2.7).
BUILTIN_OPERATORS = frozenset(n for n in BUILTIN_NAMES if NAME_RE.fullmatch(n))
READ_ONLY = READ_ONLY_SYMBOLS


def is_plain_name(text: str) -> bool:
    """``text`` can be written as a bare name (lexes as one NAME, not a reserved word)."""
    return NAME_RE.fullmatch(text) is not None and text not in RESERVED
