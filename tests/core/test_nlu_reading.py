"""What the NLU understood, for the trace: the intent, its confidence and the runner-up."""

from __future__ import annotations

from typing import Any

import pytest

from dmpl_core import Session, load_program
from dmpl_core.nlu import ExampleClassifier, Reading, read_with

SIZES: dict[str, list[str]] = {
    "size.large": ["large", "a large one", "large please"],
    "size.small": ["small", "a small one", "small please"],
    "greeting.bye": ["bye", "goodbye"],
}


@pytest.fixture(scope="module")
def sizes() -> ExampleClassifier:
    return ExampleClassifier(SIZES)


def test_the_reading_agrees_with_classify_and_names_the_runner_up(sizes: ExampleClassifier) -> None:
    for text in ("a large one please", "smal pleese", "goodbye now", "purple"):
        r = sizes.understand(text)
        assert (r.intent, r.confidence) == sizes.classify(text), text
        scores = sizes.scores(text)
        ranked = sorted(scores, key=lambda k: (-scores[k], k))
        assert r.best == ranked[0] and r.runner_up == ranked[1], text
        assert r.runner_up_confidence == pytest.approx(scores[ranked[1]])
        assert 0.0 <= r.runner_up_confidence <= r.confidence <= 1.0
        assert r.threshold == sizes.threshold and not r.exact
    large = sizes.understand("a large one please")
    assert large.intent == "size.large" and large.runner_up == "size.small"


def test_below_the_threshold_there_is_no_intent_but_a_nearest_one(sizes: ExampleClassifier) -> None:
    r = sizes.understand("purple")
    assert r.intent is None and r.confidence < sizes.threshold
    strict = ExampleClassifier(SIZES, threshold=0.99).understand("large pls")
    assert strict.intent is None and strict.best == "size.large" and strict.confidence > 0.3


def test_an_exact_example_is_certain_and_not_scored(sizes: ExampleClassifier) -> None:
    r = sizes.understand("  Small ")
    assert (r.intent, r.confidence, r.exact, r.runner_up) == ("size.small", 1.0, True, None)
    assert r.to_json() == {"intent": "size.small", "confidence": 1.0, "best": "size.small",
                           "runner_up": None, "exact": True, "threshold": sizes.threshold}
    sizes._nearest.cache_clear()
    sizes.understand("large")
    assert sizes._nearest.cache_info().misses == 0  # the fast path classify takes


def test_no_examples_and_a_classify_only_nlu() -> None:
    assert ExampleClassifier({}).understand("hi") == Reading(None, 0.0, threshold=0.3)

    class Fixed:
        def classify(self, text: str) -> tuple[str | None, float]:
            return "answer.yes", 0.7

    assert read_with(Fixed(), "sure") == Reading("answer.yes", 0.7, "answer.yes")


DOC: dict[str, Any] = {
    "dmpl": "1.0",
    "intents": SIZES,
    "main": {"@do": [{"@act": "`Which size?`"},
                     {"await": ["input"], "@act": ["get", "`intent`", "_input"]}]},
}


def test_each_text_input_puts_a_reading_in_the_trace() -> None:
    s = Session(load_program(DOC), seed=0)
    assert not [t for t in s.start().trace if t["type"] == "nlu"]
    turn = s.input("a large one please")
    (nlu,) = [t for t in turn.trace if t["type"] == "nlu"]
    assert nlu["text"] == "a large one please" and nlu["intent"] == "size.large"
    assert nlu["runner_up"]["intent"] == "size.small"
    assert nlu["runner_up"]["confidence"] < nlu["confidence"] <= 1.0
    assert turn.acts == ["size.large", "Which size?"]
    # An input that names its intent is not read by the NLU: nothing to report.
    given = s.input("whatever", intent="size.small")
    assert [t for t in given.trace if t["type"] == "nlu"] == []


def test_the_cli_trace_says_what_was_understood() -> None:
    import io

    from dmpl_core.cli.chat import show_trace

    s = Session(load_program(DOC), seed=0)
    s.start()
    out = io.StringIO()
    show_trace(s.input("a large one please"), out)
    line = out.getvalue().splitlines()[0]
    assert line.startswith("  [understood] size.large (") and "; runner-up size.small (" in line
    out = io.StringIO()
    show_trace(s.input("purple"), out)
    assert "no intent (nearest size." in out.getvalue() and "below the threshold" in out.getvalue()



def test_the_visible_input_carries_the_confidence_of_its_intent() -> None:
    """``_confidence``: the NLU's confidence in the intent it read, 1 for an intent that came
    with the input, 0 when there is no intent (a policy can trust only sure readings), null
    with no input; ``_input`` keeps its three fields (§2.7)."""
    doc: dict[str, Any] = {
        "dmpl": "1.0",
        "intents": SIZES,
        "main": {"@do": [{"@act": ["", "`Which size?`", "_confidence"]},
                         {"await": ["input"], "@act": ["", "_confidence", "_input"]}]},
    }
    s = Session(load_program(doc), seed=0)
    assert s.start().acts[0] == ["Which size?", None]
    reading = ExampleClassifier(SIZES).understand("a large one please")
    assert reading.intent == "size.large" and 0.3 <= reading.confidence < 1.0
    def seen(text: str, intent: str | None) -> dict[str, Any]:
        return {"text": text, "intent": intent, "entities": {}}

    assert s.input("a large one please").acts[0] == [reading.confidence,
                                                     seen("a large one please", "size.large")]
    assert s.input("large").acts[0] == [1.0, seen("large", "size.large")]  # word for word
    assert s.input("purple").acts[0] == [0.0, seen("purple", None)]  # no intent, no confidence
    assert s.input("whatever", intent="size.small").acts[0] == [1.0, seen("whatever",
                                                                          "size.small")]

