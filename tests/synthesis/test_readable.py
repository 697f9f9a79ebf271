"""The learned policy written for a reader (issue 10 items 1-3): rules grouped by situation
with their evidence, bookkeeping in one marked place, real words for every act, events as
events; and behaviour exactly that of the learned program."""

from __future__ import annotations

import importlib
import re
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

import dmpl_core.synthesis.emit as emit
from dmpl_core import load_program, validate
from dmpl_core.errors import ValidationError
from dmpl_core.synthesis import (
    ModelReplayer,
    Options,
    PolicyReplayer,
    evaluate,
    load_transcripts,
    synthesize,
)
from dmpl_core.synthesis._slots import template_of
from dmpl_core.synthesis._utterances import typical
from dmpl_core.synthesis.emit import KEEPS_TRACK, rules_at, rules_of
from dmpl_core.textsyntax import format_document

# the module, not the function the package exports under the same name
pipeline = importlib.import_module("dmpl_core.synthesis.synthesize")
FAST = Options(iterations=150, chains=1)


def _star(data_dir: Path) -> list[Any]:
    return load_transcripts([data_dir / "star" / "train"])


def _cake(data_dir: Path) -> list[Any]:
    return load_transcripts([data_dir / "cake"])[:4]


def _acts(branch: dict[str, Any]) -> list[dict[str, Any]]:
    return [s["@act"] for s in branch["@do"] if "@act" in s]


def test_bookkeeping_lives_before_and_after_the_rules(data_dir: Path) -> None:
    doc = synthesize(_star(data_dir), seed=0, options=FAST).document
    assert validate(doc).valid
    main = doc["main"]["@do"]
    at = rules_at(doc)
    assert [i for i, s in enumerate(main) if s.get("note", "").startswith(KEEPS_TRACK)] == [
        at - 1, at + 1]
    assert "inputs" not in doc["fluents"]  # no counter of inputs: a received input is progress
    for branch in rules_of(doc)[:-1]:
        body = branch["@do"]
        if not body:  # a rule that waits where the transcripts wait: it says and sets nothing
            assert "→ wait for the user" in branch["note"] and "if" in branch
            continue
        acts = _acts(branch)
        # what the rule says, the step it did, and at most its one meaningful fluent
        assert body[:len(acts)] == [{"@act": a} for a in acts]
        assert body[len(acts)] == {"@set": "`step`", "val": body[len(acts)]["val"]}
        assert len(body) - len(acts) <= 2
        assert all(s.get("val") is True for s in body[len(acts) + 1:])
        assert not any(s.get("@set") in ("`last_act`", "`prev_act`", "`burst`") for s in body)


@pytest.mark.usefixtures("keep_confident_layer")  # its notes are read here too
def test_rules_read_as_situations_with_their_evidence(data_dir: Path) -> None:
    train = _star(data_dir)
    doc = synthesize(train, seed=0, options=FAST).document
    ids = {t.id for t in train}
    notes = [b["note"] for b in rules_of(doc)[:-1]]
    first = notes[0]
    assert first.startswith("at the start: when the user says something like “")
    # confident readings decide whatever the history says, in one block
    sure = [k for k, n in enumerate(notes) if n.startswith("whatever came before: ")]
    assert sure and sure == list(range(sure[0], sure[0] + len(sure)))
    assert all(re.match(r"whatever came before: when the user says something like “[^”]+” "
                        r"and the bot is sure what they meant → ", notes[k]) for k in sure)
    assert " → " in first
    for note in notes:
        m = re.search(r" — held (\d+) of (\d+) times in training \(([^)]*)\)$", note)
        assert m or note.endswith("never applied in training: a fallback"), note
        if m:
            assert int(m[1]) <= int(m[2])
            named = re.sub(r" and \d+ more$", "", m[3])
            assert set(named.split(", ")) <= ids or named == "no transcript"
    # an event is the backend's, never the user's
    events = [n for n in notes if "query_success" in n]
    assert events and all("when the backend reports query_success" in n for n in events)
    assert not any("the user says query_success" in n for n in notes)
    # declared as an intent with no examples: the NLU never reads it from words, the validator
    # knows it, and the studio tells it is an event
    assert doc["intents"]["query_success"] == []
    assert not [w for w in validate(doc).warnings if w.code == "input_not_intent"]
    # situations come in groups: within the situated rules a situation does not come back
    situations = [re.match(r"(at the start|after [^:(]+)", n) for n in notes]
    seen: list[str] = []
    for s in situations:
        if s is None:
            break
        here = s[1].strip()
        if not seen or seen[-1] != here:
            assert here not in seen, here
            seen.append(here)
    assert len(seen) >= 3


def test_every_learned_act_carries_real_words(data_dir: Path) -> None:
    for train in (_star(data_dir), _cake(data_dir)):
        found = synthesize(train, seed=0, options=FAST)
        doc, slots = found.document, found.graph.slots
        said: dict[str, set[str]] = {}
        # the cake vendor's order acts are templates: their words are the transcripts'
        # with the order's values as slots
        for t in (train if slots is None else [slots.templated(t) for t in train]):
            for turn in t.turns:
                if turn.speaker == "system" and turn.labelled and turn.intent and turn.text:
                    said.setdefault(turn.intent, set()).add(turn.text)
        acts = [a for b in rules_of(doc) for a in _acts(b)]
        assert acts
        # the cake vendor's are filled from what the user named; STAR's are whole labels
        assert any(isinstance(a["`text`"], list) for a in acts) == (slots is not None)
        for a in acts:
            intent, text = template_of(a["`intent`"]), template_of(a["`text`"])
            assert intent and text
            if intent in said:
                assert text in said[intent]
            else:  # never said with words (STAR's query): named, never empty
                assert text == f"({intent})"
    assert any(a["`text`"] == "`(query)`" for b in rules_of(synthesize(
        _star(data_dir), seed=0, options=FAST).document) for a in _acts(b))


def test_the_typical_utterance_is_the_one_most_like_the_others() -> None:
    rain = "Rain, all week."
    a = "It will be Sunny all day on Monday in Paris."
    b = "It will be Sunny all day on Tuesday in Rome."
    assert typical(Counter([rain, a, b])) == a
    assert typical(Counter(["Bye!", "Goodbye.", "Goodbye."])) == "Goodbye."
    assert typical(Counter(["only"])) == "only"


@pytest.mark.parametrize("which", ["star", "cake"])
def test_grouping_changes_no_choice(data_dir: Path, which: str,
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """Teacher forcing and free runs of the grouped document equal those of the same rules in
    the order the search left them (what the policy did before it was written by situation)."""
    train = _star(data_dir) if which == "star" else _cake(data_dir)
    test = load_transcripts([data_dir / "star" / "test"]) if which == "star" else load_transcripts(
        [data_dir / "cake"])[4:]
    grouped = synthesize(train, seed=1, options=FAST)
    monkeypatch.setattr(pipeline, "grouped", lambda rules: list(rules))
    monkeypatch.setattr(emit, "grouped", lambda rules: list(rules))
    plain = synthesize(train, seed=1, options=FAST)
    assert rules_of(plain.document) != rules_of(grouped.document)  # it did move rules
    for data in (train, test):
        a = evaluate(PolicyReplayer(load_program(grouped.document), seed=1), data)
        b = evaluate(PolicyReplayer(load_program(plain.document), seed=1), data)
        assert a == b
        model = evaluate(ModelReplayer(grouped.graph, grouped.rules,
                                       load_program(grouped.document).classifier), data)
        assert model["summary"] == a["summary"]


def test_training_replay_scores_as_before(data_dir: Path) -> None:
    """Teacher-forced replay of the policy's own training transcripts, at the default options:
    the figures the previous writer of the document gave (measured before this change, seed 0:
    weather 0.857 / +0.735 on these five transcripts, cake 4 train 0.979 / +0.750)."""
    for train, acc, aln in ((_star(data_dir), 0.8571, 0.7352), (_cake(data_dir), None, None)):
        doc = synthesize(train, seed=0).document
        s = evaluate(PolicyReplayer(load_program(doc), seed=0), train)["summary"]
        if acc is not None:
            assert (round(s["accuracy"], 4), round(s["alignment"], 4)) == (acc, aln)
        else:
            assert s["accuracy"] > 0.9


def test_the_text_syntax_refuses_a_learned_policy_clearly(data_dir: Path) -> None:
    """A learned policy does not fit the text syntax (act payloads are dictionaries, rules
    carry notes, bookkeeping runs around the choice): the formatter says where and why."""
    doc = synthesize(_cake(data_dir), seed=0, options=FAST).document
    doc.pop("nlu", None)
    with pytest.raises(ValidationError) as err:
        format_document(doc)
    issue = err.value.issues[0]
    assert issue.code == "not_text_syntax" and issue.pointer.startswith("/main")


def test_a_step_in_words() -> None:
    from dmpl_core.synthesis._wording import act_phrase

    assert act_phrase("weather_ask_location", None) == "asking for the location"
    assert act_phrase("weather_inform_forecast", "It will be sunny.") == "telling the forecast"
    assert act_phrase("question.cake.type", "Which kind?") == "asking about the cake type"
    assert act_phrase("question.what-user-wants", None) == "asking what user wants"
    # an order slot is one word, named as the policy's fluent
    assert act_phrase("question.{cake_or_cupcakes}.flavor", None) == (
        "asking about the {cake_or_cupcakes} flavor")
    assert act_phrase("hello", "Hello, how can I help?") == "saying “Hello, how can I help?”"
    assert act_phrase("query", None) == "“query”"
    long = act_phrase("x", "It will be Cloudy all day on Friday in Los Angeles, with rain.")
    assert long.endswith("…”") and len(long) < 70
