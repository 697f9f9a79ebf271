"""A document's NLU blend: ``"nlu": {"char_weight": c, "nearest_weight": n}`` (docs/nlu.md)."""

from __future__ import annotations

import pytest

from dmpl_core.errors import DmplError
from dmpl_core.nlu import CHAR_WEIGHT, NEAREST_WEIGHT, ExampleClassifier
from dmpl_core.program import load_program
from dmpl_core.validation import validate

INTENTS = {"cake": ["I'd like a cake", "a big cake please"], "cupcakes": ["some cupcakes"]}


def test_the_defaults_are_the_classifiers_constants() -> None:
    default = ExampleClassifier(INTENTS)
    same = ExampleClassifier(INTENTS, char_weight=CHAR_WEIGHT, nearest_weight=NEAREST_WEIGHT)
    assert default.scores("a cake for me") == same.scores("a cake for me")


def test_the_weights_move_the_scores_as_documented() -> None:
    # words only: an utterance sharing no whole word with an intent scores 0 for it
    words = ExampleClassifier(INTENTS, char_weight=0.0)
    assert words.scores("cupcake")["cupcakes"] == 0.0
    assert ExampleClassifier(INTENTS, char_weight=1.0).scores("cupcake")["cupcakes"] > 0.3
    # nearest example only: an exact copy of one example of a two-example intent scores 1
    nearest = ExampleClassifier(INTENTS, nearest_weight=1.0)
    assert nearest.scores("a big cake please!")["cake"] == pytest.approx(1.0)
    assert ExampleClassifier(INTENTS).scores("a big cake please!")["cake"] < 1.0


@pytest.mark.parametrize("key", ["char_weight", "nearest_weight"])
def test_bad_weights_are_refused(key: str) -> None:
    with pytest.raises(DmplError, match="from 0 to 1"):
        ExampleClassifier(INTENTS, **{key: 1.2})
    doc = {"dmpl": "1.0", "intents": INTENTS, "nlu": {key: -1}, "main": {"@act": "`a`"}}
    assert [(i.pointer, i.code) for i in validate(doc).errors] == [(f"/nlu/{key}", "bad_threshold")]
    doc["nlu"] = {key: "high"}
    assert [(i.pointer, i.code) for i in validate(doc).errors] == [(f"/nlu/{key}", "bad_type")]


def test_a_program_reads_with_its_documents_blend() -> None:
    doc = {"dmpl": "1.0", "intents": INTENTS, "nlu": {"char_weight": 0.6, "nearest_weight": 0.8},
           "main": {"@act": "`a`"}}
    assert validate(doc).errors == []
    clf = load_program(doc).classifier
    assert (clf.char_weight, clf.nearest_weight) == (0.6, 0.8)
    assert clf.scores("cakes") == ExampleClassifier(INTENTS, char_weight=0.6,
                                                    nearest_weight=0.8).scores("cakes")
