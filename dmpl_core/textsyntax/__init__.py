"""The dissertation's appendix A text syntax: compile it to policy documents and back.

See docs/text-syntax.md for the language and the decisions behind it.
"""

from __future__ import annotations

from typing import Any

from dmpl_core.textsyntax._compiler import compile_parsed, parse_text
from dmpl_core.textsyntax._formatter import format_document
from dmpl_core.textsyntax._parser import DEFAULT_DEPTH, Parsed

__all__ = ["DEFAULT_DEPTH", "Parsed", "compile_text", "format_document", "parse_text"]


def compile_text(text: str, source: str = "<text>") -> dict[str, Any]:
    """Compile appendix A text to a policy document; raises only ``TextSyntaxError``."""
    return compile_parsed(parse_text(text, source), source)
