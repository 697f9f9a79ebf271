"""Transcripts: JSON, JSON Lines and TSV files imported into one model.

Bad input is collected over the whole set and raised as one ``TranscriptError``
(file, line or JSON Pointer, reason); nothing is half-imported.
"""

from __future__ import annotations

import io
import json
import os
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from dmpl_core.errors import TranscriptError, TranscriptProblem

SPEAKERS = ("system", "user", "event")
SUFFIXES = (".json", ".jsonl", ".tsv")
UNLABELLED = ("custom",)


@dataclass(frozen=True)
class Turn:
    """One turn: who spoke, the dialogue-act label (or None) and the utterance (or None)."""

    speaker: str
    intent: str | None
    text: str | None
    topic: str | None = None

    @property
    def labelled(self) -> bool:
        """True when the intent is a real label (not ``None`` and not ``custom``)."""
        return self.intent is not None and self.intent not in UNLABELLED

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"speaker": self.speaker, "intent": self.intent, "text": self.text}
        if self.topic is not None:
            out["topic"] = self.topic
        return out


@dataclass(frozen=True)
class Transcript:
    """One recorded conversation."""

    id: str
    turns: tuple[Turn, ...]
    meta: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "meta": dict(self.meta), "turns": [t.to_json() for t in self.turns]}


class _Problems:
    def __init__(self) -> None:
        self.items: list[TranscriptProblem] = []

    def add(self, file: str, reason: str, line: int | None = None, pointer: str | None = None) -> None:
        self.items.append(TranscriptProblem(file=file, reason=reason, line=line, pointer=pointer))


def _opt_str(value: Any) -> str | None:
    return value if isinstance(value, str) else None


def _turn_from_json(
    obj: Any, name: str, ptr: str, line: int | None, problems: _Problems
) -> Turn | None:
    if not isinstance(obj, dict):
        problems.add(name, "a turn must be an object", line, ptr)
        return None
    speaker = obj.get("speaker")
    if speaker not in SPEAKERS:
        problems.add(name, f"unknown speaker {speaker!r} (expected system, user or event)", line,
                     f"{ptr}/speaker")
        return None
    ok = True
    for key in ("intent", "text", "topic"):
        if obj.get(key) is not None and not isinstance(obj[key], str):
            problems.add(name, f"{key} must be a string or null", line, f"{ptr}/{key}")
            ok = False
    intent, text = _opt_str(obj.get("intent")), _opt_str(obj.get("text"))
    if ok and intent is None and text is None:
        problems.add(name, "turn has neither intent nor text", line, ptr)
        ok = False
    if not ok:
        return None
    return Turn(speaker, intent or None, text, _opt_str(obj.get("topic")))


def _transcript_from_json(
    obj: Any, name: str, default_id: str, line: int | None, problems: _Problems
) -> Transcript | None:
    if not isinstance(obj, dict):
        problems.add(name, "a transcript must be an object with \"turns\"", line, "")
        return None
    turns_raw = obj.get("turns")
    if not isinstance(turns_raw, list):
        problems.add(name, "\"turns\" must be a list", line, "/turns")
        return None
    if not turns_raw:
        problems.add(name, "empty transcript (no turns)", line, "/turns")
        return None
    before = len(problems.items)
    turns = [_turn_from_json(t, name, f"/turns/{i}", line, problems) for i, t in enumerate(turns_raw)]
    tid = obj.get("id", default_id)
    if not isinstance(tid, str) or not tid:
        problems.add(name, "\"id\" must be a non-empty string", line, "/id")
    meta = obj.get("meta", {})
    if not isinstance(meta, dict):
        problems.add(name, "\"meta\" must be an object", line, "/meta")
    if len(problems.items) > before:
        return None
    return Transcript(str(tid), tuple(t for t in turns if t is not None), dict(meta), name)


def _unreadable(exc: RecursionError | ValueError) -> str:
    """What ``json.loads`` could not read although the text may be JSON: nesting deeper than
    Python recurses, or an integer longer than ``sys.get_int_max_str_digits()``."""
    if isinstance(exc, RecursionError):
        return "invalid JSON: nested too deeply"
    return f"invalid JSON: a number with more than {sys.get_int_max_str_digits()} digits"


def _parse_json(text: str, name: str, stem: str, problems: _Problems) -> list[Transcript]:
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        problems.add(name, f"invalid JSON: {exc.msg} (column {exc.colno})", exc.lineno)
        return []
    except (RecursionError, ValueError) as exc:
        problems.add(name, _unreadable(exc))
        return []
    if isinstance(obj, list):  # a JSON array of transcripts is accepted too
        out = []
        for i, item in enumerate(obj):
            sub = _Problems()
            t = _transcript_from_json(item, name, f"{stem}-{i + 1}", None, sub)
            for p in sub.items:
                problems.add(name, p.reason, None, f"/{i}{p.pointer or ''}")
            if t is not None:
                out.append(t)
        if not obj:
            problems.add(name, "empty list of transcripts", None, "")
        return out
    t = _transcript_from_json(obj, name, stem, None, problems)
    return [t] if t is not None else []


def _parse_jsonl(lines: Iterable[bytes], name: str, stem: str, problems: _Problems
                 ) -> Iterator[Transcript]:
    """One transcript per line, as a stream: a line is decoded, parsed and dropped before the
    next is read (lines end at ``\\n``, as JSON Lines say)."""
    found = False
    before = len(problems.items)
    offset = 0
    for lineno, raw in enumerate(lines, start=1):
        start, offset = offset, offset + len(raw)
        if lineno == 1:
            raw = raw.removeprefix(b"\xef\xbb\xbf")
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            problems.add(name, f"not valid UTF-8 (byte {start + exc.start})", lineno)
            continue
        if not text.strip():
            continue
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            problems.add(name, f"invalid JSON: {exc.msg} (column {exc.colno})", lineno)
            continue
        except (RecursionError, ValueError) as exc:
            problems.add(name, _unreadable(exc), lineno)
            continue
        t = _transcript_from_json(obj, name, f"{stem}-{lineno}", lineno, problems)
        if t is not None:
            found = True
            yield t
    if not found and len(problems.items) == before:
        problems.add(name, "empty file (no transcripts)")


def _parse_tsv(text: str, name: str, stem: str, problems: _Problems) -> list[Transcript]:
    lines = text.splitlines()
    if not lines:
        problems.add(name, "empty file (no header, no turns)", 1)
        return []
    header = [h.strip().lower() for h in lines[0].split("\t")]
    if header not in (["agent", "intent", "utterance"], ["agent", "intent", "utterance", "topic"]):
        problems.add(name, "header must be agent<TAB>intent<TAB>utterance[<TAB>topic]", 1)
        return []
    width = len(header)
    turns: list[Turn] = []
    before = len(problems.items)
    for lineno, raw in enumerate(lines[1:], start=2):
        if not raw.strip():
            continue
        cells = raw.split("\t")
        if len(cells) != width:
            problems.add(name, f"expected {width} tab-separated fields, found {len(cells)}", lineno)
            continue
        speaker = cells[0].strip()
        if speaker not in SPEAKERS:
            problems.add(name, f"unknown speaker {speaker!r} (expected system, user or event)",
                         lineno)
            continue
        intent = cells[1].strip() or None
        utterance = cells[2] if cells[2].strip() else None
        if intent is None and utterance is None:
            problems.add(name, "turn has neither intent nor text", lineno)
            continue
        topic = cells[3].strip() or None if width == 4 else None
        turns.append(Turn(speaker, intent, utterance, topic))
    if len(problems.items) > before:
        return []
    if not turns:
        problems.add(name, "empty transcript (no turns)", 2)
        return []
    return [Transcript(stem, tuple(turns), {}, name)]


def parse_transcript_bytes(data: bytes, name: str) -> list[Transcript]:
    """Parse one file's content; the format follows the name's suffix (``.tsv``,
    ``.jsonl``, else JSON). Raises ``TranscriptError`` on any problem."""
    problems = _Problems()
    out = list(_parse_stream(io.BytesIO(data), name, problems))
    if problems.items:
        raise TranscriptError(problems.items)
    return out


def transcript_from_json(obj: Any, name: str) -> Transcript:
    """One transcript from the core's JSON form (``Transcript.to_json``); ``name`` is its
    source. Raises ``TranscriptError`` on any problem."""
    problems = _Problems()
    t = _transcript_from_json(obj, name, name, None, problems)
    if t is None:
        raise TranscriptError(problems.items)
    return t


def _stem(name: str) -> str:
    return Path(name).name.rsplit(".", 1)[0] or name


def _parse_stream(stream: IO[bytes], name: str, problems: _Problems) -> Iterator[Transcript]:
    """One file's transcripts as they are read: JSON Lines line by line; a JSON or TSV file
    is one document, read whole (one file at a time)."""
    if name.lower().endswith(".jsonl"):
        yield from _parse_jsonl(stream, name, _stem(name), problems)
        return
    yield from _parse_one(stream.read(), name, problems)


def _parse_one(data: bytes, name: str, problems: _Problems) -> list[Transcript]:
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        problems.add(name, f"not valid UTF-8 (byte {exc.start})", line)
        return []
    text = text.removeprefix("\ufeff")
    stem = _stem(name)
    if name.lower().endswith(".tsv"):
        return _parse_tsv(text, name, stem, problems)
    return _parse_json(text, name, stem, problems)


class TranscriptReader:
    """Files read as a stream of transcripts, all or nothing: ``read`` yields each good
    transcript of one file as it is parsed (a JSON Lines file line by line); every problem
    of every file (duplicate ids across files included) is kept, and ``finish`` raises them
    together. A caller keeps what it was given only when ``finish`` returns."""

    def __init__(self) -> None:
        self._problems = _Problems()
        self._seen: dict[str, str] = {}
        self.files = 0
        self.count = 0

    @property
    def failed(self) -> bool:
        """Whether a problem was found so far (the caller may stop keeping transcripts)."""
        return bool(self._problems.items)

    def read(self, stream: IO[bytes], name: str) -> Iterator[Transcript]:
        """The good transcripts of one file (``name`` chooses the format, as for
        ``parse_transcript_bytes``); its problems are kept for ``finish``."""
        self.files += 1
        for t in _parse_stream(stream, name, self._problems):
            if t.id in self._seen:
                self._problems.add(t.source, f"duplicate transcript id {t.id!r} (also in "
                                   f"{self._seen[t.id]})", pointer="/id")
                continue
            self._seen[t.id] = t.source
            self.count += 1
            yield t

    def finish(self) -> None:
        """Raise ``TranscriptError`` with every problem found (no files, no transcripts)."""
        if not self.files:
            self._problems.add("<input>", "no transcript files given")
        elif not self.count and not self._problems.items:
            self._problems.add("<input>", "no transcripts found")
        if self._problems.items:
            raise TranscriptError(self._problems.items)


def load_files(files: Iterable[tuple[str, bytes]]) -> list[Transcript]:
    """Import ``(name, content)`` pairs all-or-nothing: every problem of every file is
    reported together, and duplicate transcript ids are an error. ``files`` may be a
    generator: each content is parsed and dropped before the next is read, so a large
    log never has all its bytes in memory at once."""
    reader = TranscriptReader()
    out: list[Transcript] = []
    for name, data in files:
        out.extend(reader.read(io.BytesIO(data), name))
    reader.finish()
    return out


def _expand(paths: Iterable[str | Path], problems: _Problems) -> list[Path]:
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(f for f in p.rglob("*") if f.is_file() and f.suffix.lower() in SUFFIXES)
            if not found:
                problems.add(str(p), "folder holds no .json, .jsonl or .tsv files")
            files.extend(found)
        elif p.is_file():
            files.append(p)
        else:
            problems.add(str(p), "no such file or folder")
    return files


class TranscriptFiles:
    """Files and folders (searched recursively for .json/.jsonl/.tsv) as a stream of
    transcripts that can be read again: each iteration reads the files anew, one at a time
    (a JSON Lines file line by line), so a log of any size is never in memory whole. Paths
    that are missing or unreadable are a ``TranscriptError`` at once; a bad file is one at
    the end of an iteration, with every problem of every file (a caller keeps nothing of an
    iteration that raised)."""

    def __init__(self, paths: Iterable[str | Path]) -> None:
        problems = _Problems()
        self.files = _expand(paths, problems)
        if problems.items:
            raise TranscriptError(problems.items)
        for f in self.files:
            if not os.access(f, os.R_OK):
                problems.add(str(f), "cannot read: Permission denied")
        if problems.items:
            raise TranscriptError(problems.items)

    def __iter__(self) -> Iterator[Transcript]:
        reader = TranscriptReader()
        for f in self.files:
            try:
                with f.open("rb") as stream:
                    yield from reader.read(stream, str(f))
            except OSError as exc:
                raise TranscriptError([TranscriptProblem(str(f), f"cannot read: {exc.strerror}")]
                                      ) from exc
        reader.finish()


def load_transcripts(paths: Iterable[str | Path]) -> list[Transcript]:
    """Import files and folders (searched recursively for .json/.jsonl/.tsv), all or
    nothing (``TranscriptFiles`` read once)."""
    return list(TranscriptFiles(paths))
