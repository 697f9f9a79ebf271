"""The package's own error types: nothing else escapes from dmpl_core."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Issue:
    """One validation finding, located by JSON Pointer."""

    pointer: str
    message: str
    suggestion: str | None = None
    code: str = "invalid"
    severity: str = "error"  # "error" blocks; "warning" does not

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"pointer": self.pointer, "message": self.message, "code": self.code}
        if self.suggestion is not None:
            out["suggestion"] = self.suggestion
        return out


class DmplError(Exception):
    """Base of every error dmpl_core raises."""


class ValidationError(DmplError):
    """A program failed validation; ``issues`` holds every error found."""

    def __init__(self, issues: list[Issue]) -> None:
        self.issues = issues
        first = issues[0] if issues else None
        where = f" at {first.pointer or '/'}" if first else ""
        super().__init__(f"{len(issues)} validation error(s){where}: {first.message if first else ''}")


class DmplRuntimeError(DmplError):
    """A runtime error of the language (§8.2): type_error, name_error, zero_division, ..."""

    def __init__(self, code: str, message: str, pointer: str | None = None) -> None:
        self.code = code
        self.message = message
        self.pointer = pointer
        # The JSON Pointer of the innermost operator call that failed, inside the statement.
        self.at: str | None = None
        super().__init__(f"{code}: {message}" + (f" (at {pointer})" if pointer is not None else ""))


class TextSyntaxError(DmplError):
    """An appendix A text-syntax file could not be compiled."""

    def __init__(self, message: str, line: int, column: int, text: str = "", source: str = "") -> None:
        self.message = message
        self.line = line
        self.column = column
        self.text = text
        self.source = source
        where = f"{source}:" if source else ""
        super().__init__(f"{where}{line}:{column}: {message}" + (f" near {text!r}" if text else ""))


@dataclass
class TranscriptProblem:
    """Where and why one transcript file is bad."""

    file: str
    reason: str
    line: int | None = None
    pointer: str | None = None

    def location(self) -> str:
        if self.line is not None:
            return f"{self.file}:{self.line}"
        if self.pointer is not None:
            return f"{self.file}#{self.pointer}"
        return self.file


class TranscriptError(DmplError):
    """Transcripts could not be imported; nothing was half-imported."""

    def __init__(self, problems: list[TranscriptProblem]) -> None:
        self.problems = problems
        lines = [f"{p.location()}: {p.reason}" for p in problems[:5]]
        super().__init__("; ".join(lines) if lines else "bad transcripts")
