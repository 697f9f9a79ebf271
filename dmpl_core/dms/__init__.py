"""DMS, the W3C Dialogue Manager Script: compile it to DMPL policy documents and back.

See docs/text-syntax.md ("DMS") for the language, and docs/language.md ("Coming from DMS / the
W3C runtime") for how its programs run here.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from dmpl_core.dms._formatter import DoesNotFit, format_dms
from dmpl_core.dms._lexer import tokenize
from dmpl_core.dms._parser import Parser
from dmpl_core.errors import TextSyntaxError

__all__ = ["DoesNotFit", "compile_dms", "compile_dms_file", "format_dms"]

# Reads a component's DMS source by name (None: there is no such component).
ComponentReader = Callable[[str], "tuple[str, str] | None"]


def compile_dms(text: str, source: str = "<dms>",
                read_component: ComponentReader | None = None) -> dict[str, Any]:
    """Compile DMS text to a policy document; raises only ``TextSyntaxError``.

    Components come from ``component "name" { … }`` blocks in the text and, for every
    ``run``/``use`` of a literal name not defined there, from ``read_component(name)``, which
    gives ``(text, source)`` (``compile_dms_file`` reads ``name.dms`` beside the file)."""
    main, components = _parse(text, source)
    if read_component is not None:
        todo = _literal_targets(main) + [n for c in components.values()
                                         for n in _literal_targets(c)]
        while todo:
            name = todo.pop()
            if name in components:
                continue
            found = read_component(name)
            if found is None:
                continue  # the validator names the missing component, with its pointer
            body, more = _parse(*found)
            components[name] = body
            for extra, stmt in more.items():
                components.setdefault(extra, stmt)
            todo.extend(_literal_targets(body))
    doc: dict[str, Any] = {"dmpl": "1.0", "main": main}
    if components:
        doc["components"] = components
    return doc


def compile_dms_file(path: str | Path) -> dict[str, Any]:
    """Compile ``path`` with the components its ``run``/``use`` name read from ``NAME.dms``
    files in the same folder (the DMS report's main.dms / math.dms layout)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise TextSyntaxError(f"cannot read it ({e})", 1, 1, "", str(path)) from e

    def read(name: str) -> tuple[str, str] | None:
        if not _safe_name(name):
            return None
        other = p.with_name(f"{name}.dms")
        if other.resolve() == p.resolve() or not other.is_file():
            return None
        try:
            return other.read_text(encoding="utf-8"), str(other)
        except (OSError, UnicodeDecodeError) as e:
            raise TextSyntaxError(f"cannot read it ({e})", 1, 1, "", str(other)) from e

    return compile_dms(text, str(path), read)


def _safe_name(name: str) -> bool:
    return bool(name) and all(c.isalnum() or c in "_-" for c in name)


def _parse(text: str, source: str) -> tuple[dict[str, Any], dict[str, Any]]:
    if not isinstance(text, str):
        raise TextSyntaxError(f"expected text, got {type(text).__name__}", 1, 1, "", source)
    parser = Parser(tokenize(text, source), source)
    try:
        statements = parser.program()
    except RecursionError:  # the nesting limit should prevent this; never crash regardless
        raise TextSyntaxError("nested too deeply", 1, 1, "", source) from None
    return {"@do": statements}, parser.components


def _literal_targets(node: Any) -> list[str]:
    """Component names that ``@run``/``@use`` statements under ``node`` spell literally."""
    out: list[str] = []
    todo = [node]
    while todo:
        n = todo.pop()
        if isinstance(n, dict):
            for key in ("@run", "@use"):
                target = n.get(key)
                if isinstance(target, str) and len(target) > 1 and target[0] == target[-1] == "`":
                    out.append(target[1:-1])
            todo.extend(n.values())
        elif isinstance(n, list):
            todo.extend(n)
    return out
