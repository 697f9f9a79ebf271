"""The thin seam to dmpl_core: validation and compiled programs (cached by content hash)."""

from __future__ import annotations

import hashlib
import json
import threading
from collections import OrderedDict
from typing import Any

import dmpl_core
from server import _gc


def canonical_json(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def content_hash(document: Any) -> str:
    return hashlib.sha256(canonical_json(document).encode()).hexdigest()


def validate(document: Any) -> dict[str, Any]:
    """``{"valid", "errors", "warnings"}`` for any JSON value (never raises)."""
    report: dict[str, Any] = dmpl_core.validate(document).to_json()
    return report


class ProgramCache:
    """Compiled programs by content hash; compiling is the costly part of loading a session."""

    def __init__(self, size: int = 256) -> None:
        self._size = size
        self._items: OrderedDict[str, Any] = OrderedDict()
        self._lock = threading.Lock()

    def peek(self, digest: str) -> Any:
        """The compiled program for ``digest`` if cached, else ``None``."""
        with self._lock:
            return self._items.get(digest)

    def get(self, digest: str, document: Any) -> Any:
        with self._lock:
            program = self._items.get(digest)
            if program is not None:
                self._items.move_to_end(digest)
                return program
        program = dmpl_core.load_program(document)
        _ = program.classifier  # built now, once, rather than inside someone's first turn
        with self._lock:
            self._items[digest] = program
            while len(self._items) > self._size:
                self._items.popitem(last=False)
        _gc.settle()  # a compiled program lives long: out of the collector's full passes
        return program
