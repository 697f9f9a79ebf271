"""Static validation of DMPL programs (§3.1, §8.1): errors that block, warnings that do not.

``validate`` never raises: whatever it is given, the answer is a report.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from typing import Any

from dmpl_core._validation_document import walk_program
from dmpl_core._validation_locks import find_locks
from dmpl_core._validation_names import MAX_DOCUMENT_CHARS, MAX_ISSUES, esc
from dmpl_core._validation_warnings import program_warnings
from dmpl_core._validation_writers import writer_warnings
from dmpl_core.errors import Issue, ValidationError


@dataclass
class ValidationReport:
    """Every error and warning found in one program."""

    errors: list[Issue] = field(default_factory=list)
    warnings: list[Issue] = field(default_factory=list)

    @property
    def valid(self) -> bool:
        return not self.errors

    def to_json(self) -> dict[str, Any]:
        return {
            "valid": self.valid,
            "errors": [i.to_json() for i in self.errors],
            "warnings": [i.to_json() for i in self.warnings],
        }


def validate(doc: Any) -> ValidationReport:
    """Check a bare statement or a policy document; never raises."""
    try:
        return _validate(doc)
    except (RecursionError, MemoryError):  # pragma: no cover - the walker bounds its depth
        return ValidationReport([Issue("", "The program is too large or too deeply nested to "
                                       "check.", code="too_large")])
    except Exception as e:  # pragma: no cover - the contract is a report for any input
        return ValidationReport([Issue("", "The program could not be checked: it contains a "
                                       f"value the checker does not understand ({e!r}).",
                                       code="not_json")])


def _validate(doc: Any) -> ValidationReport:
    size = _serialized_size(doc)
    if size is not None and size > MAX_DOCUMENT_CHARS:
        mb = MAX_DOCUMENT_CHARS // (1024 * 1024)
        return ValidationReport([Issue("", f"The program is too large: {size / 1048576:.1f} MB "
                                       f"of JSON, more than the {mb} MB allowed. Split it into "
                                       "smaller policies.", code="too_large")])
    walker = walk_program(doc)
    warnings = walker.warnings + program_warnings(walker)
    if not walker.errors:  # a valid document is bounded in depth: the lock walk can recurse
        warnings += find_locks(doc)[1]
        warnings += writer_warnings(doc)
    warnings.sort(key=_document_order)
    return ValidationReport(_capped(walker.errors, "errors"), _capped(warnings, "warnings"))


def _document_order(issue: Issue) -> tuple[tuple[int, int | str], ...]:
    """Sort key: list indices compare as numbers, so /@do/10 follows /@do/2."""
    return tuple((0, int(t)) if t.isdigit() else (1, t) for t in issue.pointer.split("/"))


def _serialized_size(doc: Any) -> int | None:
    """Length of the compact JSON text, or None when it is not serialisable as is."""
    try:
        return len(json.dumps(doc, ensure_ascii=False, separators=(",", ":"),
                              allow_nan=False, check_circular=False))
    except (TypeError, ValueError, RecursionError):
        return None  # the walker explains what is wrong, and where


def _capped(issues: list[Issue], what: str) -> list[Issue]:
    if len(issues) <= MAX_ISSUES:
        return issues
    more = len(issues) - MAX_ISSUES
    last = issues[0]
    return [*issues[:MAX_ISSUES], Issue("", f"... and {more} more {what} not shown. Fix the "
                                        "ones above first.", code="too_many_issues",
                                        severity=last.severity)]


# ---- JSON text ---------------------------------------------------------------------------

_NON_JSON_CONSTANT = re.compile(r'"(?:[^"\\]|\\.)*"|(NaN|-?Infinity)')


class _Duplicate(Exception):
    pass


def parse_json_text(text: str, source: str = "<input>") -> Any:
    """Parse JSON text; malformed text raises ``ValidationError`` naming line and column."""
    if not isinstance(text, str):
        raise ValidationError([Issue("", f"{source}: expected JSON text, got "
                                     f"{type(text).__name__}.", code="malformed_json")])
    dupes: list[tuple[int, str]] = []

    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        d = dict(items)
        if len(d) != len(items):
            seen: set[str] = set()
            for k, _ in items:
                if k in seen:
                    dupes.append((id(d), k))
                    break
                seen.add(k)
        return d

    def constant(name: str) -> Any:
        raise _Duplicate(name)

    try:
        doc = json.loads(text, object_pairs_hook=pairs, parse_constant=constant)
    except json.JSONDecodeError as e:
        raise ValidationError([Issue("", f"{source} is not valid JSON: {e.msg} at line "
                                     f"{e.lineno}, column {e.colno}.", code="malformed_json")]
                              ) from None
    except _Duplicate as e:
        line, col = _locate_constant(text)
        raise ValidationError([Issue("", f"{source} is not valid JSON: {e.args[0]} is not a "
                                     f"JSON number (line {line}, column {col}).",
                                     code="malformed_json")]) from None
    except RecursionError:
        raise ValidationError([Issue("", f"{source} is nested too deeply to read (line 1, "
                                     "column 1 starts a structure hundreds of levels deep).",
                                     code="malformed_json")]) from None
    if dupes:
        obj_id, key = dupes[0]
        where = _find(doc, obj_id)
        raise ValidationError([Issue(where if where is not None else "",
                                     f'{source}: the key "{key}" appears twice in the same '
                                     "object; only one would be kept. Remove or rename one.",
                                     code="duplicate_key")])
    return doc


def _locate_constant(text: str) -> tuple[int, int]:
    for m in _NON_JSON_CONSTANT.finditer(text):
        if m.group(1):
            before = text[: m.start(1)]
            return before.count("\n") + 1, m.start(1) - (before.rfind("\n") + 1) + 1
    return 1, 1


def _find(doc: Any, target: int) -> str | None:
    """The pointer of the object with ``id`` target (iterative: any depth)."""
    stack: list[tuple[Any, str]] = [(doc, "")]
    while stack:
        node, ptr = stack.pop()
        if id(node) == target:
            return ptr
        if isinstance(node, dict):
            stack.extend((v, f"{ptr}/{esc(k)}") for k, v in node.items())
        elif isinstance(node, list):
            stack.extend((v, f"{ptr}/{i}") for i, v in enumerate(node))
    return None


__all__ = ["ValidationReport", "parse_json_text", "validate"]
