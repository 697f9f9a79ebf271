"""Reading a program file for the CLI: JSON, the appendix A text syntax (``.dmpl``) or DMS
(``.dms``, the W3C Dialogue Manager Script)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TextIO

from dmpl_core.errors import DmplError, TextSyntaxError, TranscriptError, ValidationError
from dmpl_core.validation import parse_json_text


def read_document(path: str) -> Any:
    """The program in ``path``: ``.dmpl`` files are compiled, anything else is parsed as JSON."""
    p = Path(path)
    if not p.exists() and "/" not in path and "\\" not in path:
        p = _bundled(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DmplError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise DmplError(f"{path}: cannot read it ({e})") from e
    if p.suffix == ".dms":
        from dmpl_core.dms import compile_dms_file

        return compile_dms_file(p)
    if p.suffix == ".dmpl":
        from dmpl_core.textsyntax import compile_text

        return compile_text(text, source=path)
    return parse_json_text(text, source=path)


def _bundled(name: str) -> Path:
    """A bundled example by name (``cake_vendor``, ``gcd.dmpl``), for installs without a checkout."""
    from dmpl_core.examples import EXAMPLES_DIR, example_path

    if name.endswith((".dmpl", ".dms")) and (EXAMPLES_DIR / name).is_file():
        return EXAMPLES_DIR / name
    return example_path(name)


def report(exc: DmplError, path: str, out: TextIO) -> int:
    """Print where and why ``path`` failed, one line per problem; returns the exit code 1."""
    if isinstance(exc, TextSyntaxError):
        near = f" (near {exc.text!r})" if exc.text else ""
        print(f"{exc.source or path}:{exc.line}:{exc.column}: {exc.message}{near}", file=out)
    elif isinstance(exc, ValidationError):
        for issue in exc.issues:
            hint = f" (suggestion: {issue.suggestion})" if issue.suggestion else ""
            print(f"{path}#{issue.pointer}: {issue.message}{hint}", file=out)
    elif isinstance(exc, TranscriptError):
        for p in exc.problems:
            print(f"{p.location()}: {p.reason}", file=out)
    else:
        print(f"{path}: {exc}", file=out)
    return 1
