from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from dmpl_core.errors import TranscriptError
from dmpl_core.synthesis.transcripts import TranscriptReader, load_files, load_transcripts

HEADER = "agent\tintent\tutterance\n"


def _problems(files: list[tuple[str, bytes]]) -> list[tuple[str, int | None, str | None, str]]:
    with pytest.raises(TranscriptError) as info:
        load_files(files)
    return [(p.file, p.line, p.pointer, p.reason) for p in info.value.problems]


def test_cake_tsv_folder_imports_in_order(data_dir: Path) -> None:
    ts = load_transcripts([data_dir / "cake"])
    assert [t.id for t in ts] == [f"cake-0{i}" for i in range(1, 8)]
    first = ts[0].turns[0]
    assert (first.speaker, first.intent, first.text) == ("system", "greeting.hello", "Hi there!")


def test_star_json_keeps_unlabelled_user_turns(data_dir: Path) -> None:
    ts = load_transcripts([data_dir / "star" / "train"])
    assert len(ts) == 5
    users = [x for t in ts for x in t.turns if x.speaker == "user"]
    assert users and all(x.intent is None and x.text for x in users)
    assert any(x.speaker == "event" for t in ts for x in t.turns)


def test_jsonl_and_tsv_topic_column() -> None:
    rows = [
        {"id": "a", "turns": [{"speaker": "system", "intent": "hi", "text": None}]},
        {"turns": [{"speaker": "user", "intent": None, "text": "yo", "topic": "t"}]},
    ]
    jsonl = "\n".join(json.dumps(r) for r in rows).encode()
    tsv = (HEADER.rstrip("\n") + "\ttopic\nsystem\thello\tHi\topen\nuser\t\tcake\torder\n").encode()
    ts = load_files([("x.jsonl", jsonl), ("y.tsv", tsv)])
    assert [t.id for t in ts] == ["a", "x-2", "y"]
    assert ts[1].turns[0].topic == "t"
    assert [x.topic for x in ts[2].turns] == ["open", "order"]
    assert ts[2].turns[1].intent is None and ts[2].turns[1].text == "cake"


def test_bad_inputs_name_file_line_and_reason() -> None:
    probs = _problems([
        ("bad.tsv", (HEADER + "system\thi\n").encode()),
        ("who.tsv", (HEADER + "robot\thi\tHi\n").encode()),
        ("none.tsv", (HEADER + "user\t\t \n").encode()),
        ("latin.tsv", (HEADER + "user\tx\tcaf\xe9\n").encode("latin-1")),
        ("empty.tsv", HEADER.encode()),
    ])
    assert probs[0][:2] == ("bad.tsv", 2) and "fields" in probs[0][3]
    assert probs[1][:2] == ("who.tsv", 2) and "speaker" in probs[1][3]
    assert probs[2][:2] == ("none.tsv", 2) and "neither" in probs[2][3]
    assert probs[3][:2] == ("latin.tsv", 2) and "UTF-8" in probs[3][3]
    assert probs[4][0] == "empty.tsv" and "empty" in probs[4][3]


def test_json_problems_carry_pointers() -> None:
    doc = {"id": "j", "turns": [{"speaker": "system", "intent": "a", "text": "A"},
                                {"speaker": "bot", "intent": "b", "text": None},
                                {"speaker": "user", "intent": None, "text": None}]}
    probs = _problems([("j.json", json.dumps(doc).encode())])
    assert [(p[2], p[0]) for p in probs] == [("/turns/1/speaker", "j.json"), ("/turns/2", "j.json")]
    bad_line = _problems([("l.jsonl", b'{"turns": []}\n{oops\n')])
    assert [(p[1], "empty" in p[3] or "JSON" in p[3]) for p in bad_line] == [(1, True), (2, True)]


def test_nothing_half_imported_and_duplicates_rejected() -> None:
    good = (HEADER + "system\thi\tHi\n").encode()
    probs = _problems([("a.tsv", good), ("b.tsv", b"nope\n")])
    assert [p[0] for p in probs] == ["b.tsv"]
    dup = _problems([("d/a.tsv", good), ("e/a.tsv", good)])
    assert "duplicate" in dup[0][3]
    assert "no transcript" in _problems([])[0][3]


def test_missing_path_is_reported(tmp_path: Path) -> None:
    with pytest.raises(TranscriptError) as info:
        load_transcripts([tmp_path / "missing.tsv"])
    assert "no such file" in info.value.problems[0].reason


def _line(tid: str) -> bytes:
    return (json.dumps({"id": tid, "turns": [{"speaker": "user", "text": "hi"}]}) + "\n").encode()


def test_a_json_lines_file_is_read_a_line_at_a_time() -> None:
    stream = io.BytesIO(_line("a") + _line("b") + _line("c"))
    reader = TranscriptReader()
    transcripts = reader.read(stream, "log.jsonl")
    assert next(transcripts).id == "a"
    assert stream.tell() == len(_line("a"))  # nothing past the first line was read yet
    assert [t.id for t in transcripts] == ["b", "c"]
    reader.finish()


def test_a_stream_reports_every_problem_by_file_and_line_and_duplicates_across_files() -> None:
    bad = _line("x") + b'{"id": "y", "turns": [\n' + b'\xff{"id": "z"}\n' + _line("a")
    reader = TranscriptReader()
    ids = [t.id for t in reader.read(io.BytesIO(_line("a")), "one.jsonl")]
    ids += [t.id for t in reader.read(io.BytesIO(bad), "two.jsonl")]
    assert ids == ["a", "x"] and reader.failed
    with pytest.raises(TranscriptError) as info:
        reader.finish()
    found = [(p.file, p.line, p.reason.split(" (")[0]) for p in info.value.problems]
    assert found == [("two.jsonl", 2, "invalid JSON: Expecting value"),
                     ("two.jsonl", 3, "not valid UTF-8"),
                     ("two.jsonl", None, "duplicate transcript id 'a'")]
    assert "(byte " + str(len(_line("x")) + len(b'{"id": "y", "turns": [\n')) + ")" in (
        info.value.problems[1].reason)
