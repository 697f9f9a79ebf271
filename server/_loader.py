"""Load policy files (JSON documents, appendix A text or DMS scripts) into the store on start."""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

from dmpl_core.dms import compile_dms_file
from dmpl_core.errors import DmplError
from dmpl_core.textsyntax import compile_text
from server._core import validate
from server.db import policies as repo
from server.db.engine import Database

log = logging.getLogger("server")


class LoadError(Exception):
    """A policy file could not be loaded; the message says which and why."""


def read_document(path: Path) -> Any:
    if path.suffix == ".dms":  # its run/use components come from NAME.dms beside it
        try:
            return compile_dms_file(path)
        except DmplError as exc:
            raise LoadError(str(exc)) from None
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".dmpl":
        try:
            return compile_text(text, source=str(path))
        except DmplError as exc:
            raise LoadError(str(exc)) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise LoadError(f"{path}:{exc.lineno}:{exc.colno}: malformed JSON: {exc.msg}") from None


def load_files(db: Database, paths: list[str]) -> list[tuple[str, int]]:
    """Create or update one policy per file (named by its ``name`` or the file stem)."""
    loaded: list[tuple[str, int]] = []
    for raw in paths:
        path = Path(raw)
        if not path.is_file():
            raise LoadError(f"{path}: no such file")
        document = read_document(path)
        report = validate(document)
        if not report["valid"]:
            first = report["errors"][0]
            raise LoadError(f"{path}: invalid at {first['pointer'] or '/'}: {first['message']}")
        name = document.get("name") if isinstance(document, dict) else None
        name = name if isinstance(name, str) and name else path.stem
        with db.write() as s, s.begin():
            policy = repo.by_name(s, name)
            if policy is None:
                policy = repo.create(s, name, document, public=False, author="dmpl serve --load",
                                     message=f"loaded from {path.name}")
                number = 1
            else:
                version, _ = repo.add_version(s, policy, document, author="dmpl serve --load",
                                              message=f"loaded from {path.name}")
                number = version.number
            s.flush()
            loaded.append((name, policy.id))
        log.info("loaded policy %r (id %d, version %d) from %s", name, policy.id, number, path)
    return loaded
