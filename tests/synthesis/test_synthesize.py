from __future__ import annotations

import re
from pathlib import Path

import pytest

from dmpl_core.errors import TranscriptError
from dmpl_core.synthesis import (
    ModelReplayer,
    NGramModel,
    NGramReplayer,
    Options,
    build_graph,
    evaluate,
    load_transcripts,
    synthesize,
)
from dmpl_core.synthesis.emit import rules_of
from dmpl_core.synthesis.transcripts import Transcript, Turn

FAST = Options(iterations=300, chains=2)


def _cake(data_dir: Path) -> tuple[list[Transcript], list[Transcript]]:
    ts = load_transcripts([data_dir / "cake"])
    return ts[:4], ts[4:]


def test_parse_graphs_cut_runs_into_patterns_of_three(data_dir: Path) -> None:
    train, _ = _cake(data_dir)
    g = build_graph(train)
    assert all(1 <= len(p.acts) <= 3 for p in g.patterns)
    opening = g.patterns[0].acts
    assert opening == ("greeting.hello", "greeting.welcome", "question.what.user-wants")
    assert all(pg.steps[0] == ("act", 0) for pg in g.graphs)  # every transcript opens so
    assert "statement.cake" in g.examples and "I'd like a cake" in g.examples["statement.cake"]


def test_synthesis_is_deterministic_and_reports_progress(data_dir: Path) -> None:
    train, _ = _cake(data_dir)
    seen: list[tuple[int, float, float]] = []
    a = synthesize(train, seed=3, options=FAST, progress=lambda *p: seen.append(p))
    b = synthesize(train, seed=3, options=FAST)
    assert a.document == b.document
    assert seen and seen[-1][0] == FAST.iterations * FAST.chains
    assert all(0.0 <= rate <= 1.0 for _, _, rate in seen)
    assert [c for _, c, _ in seen] == sorted((c for _, c, _ in seen), reverse=True)


def test_synthesized_policy_reproduces_training_and_beats_ngram(data_dir: Path) -> None:
    train, test = _cake(data_dir)
    s = synthesize(train, seed=0, options=FAST)
    ours = ModelReplayer(s.graph, s.rules)
    base = NGramReplayer(NGramModel(train))
    tr = evaluate(ours, train)["summary"]
    assert tr["alignment"] > evaluate(base, train)["summary"]["alignment"]
    te, te_base = evaluate(ours, test)["summary"], evaluate(base, test)["summary"]
    assert te["accuracy"] > te_base["accuracy"]
    assert te["alignment"] > te_base["alignment"]


def test_document_is_readable(data_dir: Path) -> None:
    train, _ = _cake(data_dir)
    doc = synthesize(train, seed=0, options=FAST).document
    assert doc["dmpl"] == "1.0"
    assert all(not name.startswith("f") or not name[1:].isdigit() for name in doc["fluents"])
    fork = rules_of(doc)
    first_act = fork[0]["@do"][0]["@act"] if "@do" in fork[0] else None
    acts = [s["@act"] for b in fork for s in b["@do"] if "@act" in s]
    assert {"`intent`", "`text`"} == set(acts[0])
    assert first_act is not None
    # each rule's note ends with its evidence: how often it held, and in which transcripts
    assert all(re.search(r" — (held \d+ of \d+ times in training \(cake-0|never applied)",
                         b["note"]) for b in fork[:-1])
    assert fork[-1]["@do"] == [] and "if" not in fork[-1]  # the branch that waits
    assert doc["intents"]["answer.yes"]
    assert doc["utility"]


def test_bad_sets_error_or_warn() -> None:
    with pytest.raises(TranscriptError):
        synthesize([])
    only_user = Transcript("u", (Turn("user", None, "hello"),))
    with pytest.raises(TranscriptError):
        synthesize([only_user])
    one = Transcript("one", (Turn("system", "hi", "Hi"), Turn("user", None, "yo"),
                             Turn("system", "bye", "Bye")))
    s = synthesize([one], options=FAST)
    assert any("only one transcript" in w for w in s.warnings)
    assert ModelReplayer(s.graph, s.rules).free_run(one) == ["hi", "bye"]


def test_odd_labels_and_long_transcripts_stay_fast() -> None:
    turns = []
    for i in range(150):
        turns.append(Turn("system", f"ask.q{i % 7}.\u00e9\"`x", "Q?"))
        turns.append(Turn("user", "answer.yes" if i % 2 else None, "yes"))
    s = synthesize([Transcript("long", tuple(turns))], options=Options(iterations=20, chains=1))
    assert s.rules
