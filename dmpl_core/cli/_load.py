"""Reading a program file for the CLI: JSON, or the appendix A text syntax (``.dmpl``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dmpl_core.errors import DmplError
from dmpl_core.validation import parse_json_text


def read_document(path: str) -> Any:
    """The program in ``path``: ``.dmpl`` files are compiled, anything else is parsed as JSON."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DmplError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise DmplError(f"{path}: cannot read it ({e})") from e
    if p.suffix == ".dmpl":
        from dmpl_core.textsyntax import compile_text

        return compile_text(text, source=path)
    return parse_json_text(text, source=path)
