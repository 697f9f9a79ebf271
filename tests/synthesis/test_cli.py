from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from dmpl_core.cli import evaluate as evaluate_cmd
from dmpl_core.cli import synth as synth_cmd
from dmpl_core.synthesis import load_transcripts
from dmpl_core.synthesis.emit import rules_of


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="dmpl")
    sub = parser.add_subparsers()
    synth_cmd.register(sub)
    evaluate_cmd.register(sub)
    return parser.parse_args(argv)


def test_synth_then_evaluate(data_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cake = data_dir / "cake"
    train = [str(cake / f"cake-0{i}.tsv") for i in range(1, 5)]
    policy, report = tmp_path / "p.json", tmp_path / "r.json"
    args = _parse(["synth", *train, "-o", str(policy), "--seed", "2", "--report", str(report),
                   "--iterations", "150"])
    assert args.func(args) == 0
    assert "best cost" in capsys.readouterr().err  # the progress bar
    assert json.loads(report.read_text())["seed"] == 2
    args = _parse(["evaluate", str(policy), str(cake / "cake-05.tsv"), "--json",
                   "--baseline", "ngram4", "--train", *train])
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["summary"]) == {"accuracy", "alignment", "n_scored"}
    entry = out["transcripts"][0]
    assert entry["id"] == "cake-05" and entry["teacher_forced"][0]["actual"] == "greeting.hello"
    assert out["baseline"]["summary"]["n_scored"] == out["summary"]["n_scored"]


def test_bad_transcripts_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.tsv"
    bad.write_text("agent\tintent\tutterance\nrobot\thi\tHi\n", encoding="utf-8")
    args = _parse(["synth", str(bad), "-o", str(tmp_path / "p.json"), "--quiet"])
    assert args.func(args) == 2
    assert f"{bad}:2: unknown speaker" in capsys.readouterr().err


def test_evaluate_reads_any_policy_and_checks_its_flags(
    data_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cake = str(data_dir / "cake" / "cake-05.tsv")
    text = Path(__file__).parents[2] / "examples" / "cake_vendor.dmpl"  # the text syntax
    args = _parse(["evaluate", str(text), cake, "--json"])
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    labelled = [x for x in load_transcripts([cake])[0].turns if x.speaker == "system"]
    assert out["summary"]["n_scored"] == len(labelled)
    assert out["transcripts"][0]["free_run"]  # it spoke (text payloads: no intents to match)
    bad = tmp_path / "bad.json"
    bad.write_text('{"dmpl": "1.0", "main": {"@fork": 3}}', encoding="utf-8")
    args = _parse(["evaluate", str(bad), cake])
    assert args.func(args) == 2
    assert f"{bad}#/main" in capsys.readouterr().err
    args = _parse(["evaluate", str(bad), cake, "--train", cake])
    assert args.func(args) == 2
    assert "--baseline ngram4" in capsys.readouterr().err
    args = _parse(["evaluate", str(tmp_path / "none.json"), cake])
    assert args.func(args) == 2
    assert "no such file" in capsys.readouterr().err


def test_synth_from_a_base_keeps_its_locks(data_dir: Path, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    cake = data_dir / "cake"
    train = [str(cake / f"cake-0{i}.tsv") for i in range(1, 5)]
    greet = {"note": "[locked] greet", "if": ["!", "greeted"],
             "@do": [{"@act": {"`intent`": "`greeting.hello`", "`text`": "`Hello!`"}},
                     {"@set": "`greeted`", "val": True}]}
    base = tmp_path / "base.json"
    base.write_text(json.dumps({"dmpl": "1.0", "fluents": {"greeted": False, "unused": 1},
                                "main": {"@fork": [greet]}}), encoding="utf-8")
    policy = tmp_path / "p.json"
    args = _parse(["synth", *train, "-o", str(policy), "--iterations", "100", "--quiet",
                   "--base", str(base)])
    assert args.func(args) == 0
    doc = json.loads(policy.read_text())
    first = rules_of(doc)[0]
    assert first["note"] == "[locked] kept from the base: /main/@fork/0"
    assert first["@do"][-1] == greet
    assert doc["fluents"]["greeted"] is False and "unused" not in doc["fluents"]
    greet["note"] = "locked: greet"
    base.write_text(json.dumps({"dmpl": "1.0", "fluents": {"greeted": False},
                                "main": {"@fork": [greet]}}), encoding="utf-8")
    assert args.func(args) == 2
    err = capsys.readouterr().err
    assert f"{base}#/main/@fork/0/note: This note looks like a lock" in err
    assert '(suggestion: write the note as "[locked] greet")' in err


def test_synth_writes_order_slots_unless_told_not_to(data_dir: Path, tmp_path: Path) -> None:
    train = [str(data_dir / "cake" / f"cake-0{i}.tsv") for i in range(1, 5)]
    plain, slotted = tmp_path / "plain.json", tmp_path / "slotted.json"
    for out, extra in ((plain, ["--no-order-slots"]), (slotted, [])):
        args = _parse(["synth", *train, "-o", str(out), "--quiet", "--iterations", "50", *extra])
        assert args.func(args) == 0
    assert "flavor" not in json.loads(plain.read_text())["fluents"]
    assert json.loads(slotted.read_text())["fluents"]["flavor"] == "chocolate"
