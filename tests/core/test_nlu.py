"""The NLU hook (§7.1): normalisation, the default example classifier, bad tables."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dmpl_core.errors import DmplError, ValidationError
from dmpl_core.nlu import (
    DEFAULT_THRESHOLD,
    ExampleClassifier,
    Nlu,
    classifier_for,
    intent_issues,
    intents_from_document,
    normalize_text,
)

BAKERY: dict[str, list[str]] = {
    "statement.cake": ["I'd like a cake", "a cake, please", "I want a cake", "cake"],
    "statement.cake.chocolate": ["a chocolate cake", "chocolate cake please"],
    "statement.cupcakes": ["some cupcakes please", "cupcakes"],
    "statement.cookies": ["cookies", "some cookies"],
    "statement.flavor.vanilla": ["vanilla", "vanilla please"],
    "answer.yes": ["yes", "sure", "yes please", "yeah", "that's fine"],
    "answer.no": ["no", "nope", "not at all", "no thanks"],
    "greeting.bye": ["bye", "goodbye", "no thanks, bye"],
    "planet.jupiter": ["jupiter", "is it jupiter", "i think it's jupiter"],
}


@pytest.fixture(scope="module")
def bakery() -> ExampleClassifier:
    return ExampleClassifier(BAKERY)


# --- normalisation ---------------------------------------------------------------------------

@pytest.mark.parametrize(("raw", "expected"), [
    ("  Hello   World \n", "hello world"),
    ("\tYES\u00a0please", "yes please"),  # tabs and no-break spaces are whitespace too
    ("Straße", "strasse"),  # case-folding, not just lower-casing
    ("", ""),
    ("   ", ""),
    ("a\r\nb", "a b"),
])
def test_normalize_text(raw: str, expected: str) -> None:
    assert normalize_text(raw) == expected


# --- exact examples --------------------------------------------------------------------------

def test_exact_example_has_confidence_one(bakery: ExampleClassifier) -> None:
    assert bakery.classify("I want a cake") == ("statement.cake", 1.0)


def test_exact_match_ignores_case_and_spacing(bakery: ExampleClassifier) -> None:
    assert bakery.classify("   NO    THANKS ") == ("answer.no", 1.0)
    assert bakery.classify("Is It\tJupiter") == ("planet.jupiter", 1.0)


# --- similarity ------------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "intent"), [
    ("chocolate cake plz", "statement.cake.chocolate"),
    ("is it Jupiter?", "planet.jupiter"),
    ("jupitr", "planet.jupiter"),
    ("yess", "answer.yes"),
    ("sure thing", "answer.yes"),
    ("nope, not diabetic", "answer.no"),
    ("goodby", "greeting.bye"),
    ("I'd like some cupcakes", "statement.cupcakes"),
    ("i would love some cookies", "statement.cookies"),
    ("vanila please", "statement.flavor.vanilla"),
    ("could i get a cake", "statement.cake"),
])
def test_paraphrases_and_typos(bakery: ExampleClassifier, text: str, intent: str) -> None:
    label, confidence = bakery.classify(text)
    assert label == intent
    assert DEFAULT_THRESHOLD <= confidence < 1.0


@pytest.mark.parametrize("text", [
    "what is the weather in paris", "tell me a joke", "my name is bob", "asdf qwer", "pizza",
    "hello", "?!", "",
])
def test_unrelated_text_has_no_intent(bakery: ExampleClassifier, text: str) -> None:
    label, score = bakery.classify(text)
    assert label is None
    assert 0.0 <= score < DEFAULT_THRESHOLD


def test_accents_do_not_matter_for_similarity() -> None:
    clf = ExampleClassifier({"dessert.creme": ["crème brûlée"], "dessert.tart": ["apple tart"]})
    assert clf.classify("creme brulee")[0] == "dessert.creme"


def test_scores_cover_every_intent_and_agree_with_classify(bakery: ExampleClassifier) -> None:
    scores = bakery.scores("chocolate cake plz")
    assert set(scores) == set(BAKERY)
    assert all(0.0 <= s <= 1.0 for s in scores.values())
    best = max(scores, key=lambda k: scores[k])
    assert bakery.classify("chocolate cake plz") == (best, scores[best])


def test_threshold_bounds() -> None:
    strict = ExampleClassifier(BAKERY, threshold=1.0)
    assert strict.classify("yes") == ("answer.yes", 1.0)
    assert strict.classify("yess")[0] is None
    lax = ExampleClassifier(BAKERY, threshold=0.0)
    assert lax.classify("weather in paris")[0] is not None  # shares n-grams with something
    assert lax.classify("qqqq") == (None, 0.0)  # shares nothing: never an intent


# --- determinism and ties --------------------------------------------------------------------

def test_exact_tie_goes_to_the_label_that_sorts_first_in_any_table_order() -> None:
    forward = ExampleClassifier({"b.hello": ["hello"], "a.hello": ["hello", "hi"]})
    backward = ExampleClassifier({"a.hello": ["hi", "hello"], "b.hello": ["hello"]})
    # An example two intents share is no certain reading: they share the certainty.
    assert forward.classify("HELLO") == backward.classify("hello") == ("a.hello", 0.5)
    reading = forward.understand("hello")
    assert (reading.intent, reading.confidence, reading.exact) == ("a.hello", 0.5, True)
    assert (reading.runner_up, reading.runner_up_confidence) == ("b.hello", 0.5)
    assert forward.classify("hi") == ("a.hello", 1.0)  # its own example alone: certain
    three = ExampleClassifier({"c": ["ok"], "a": ["ok"], "b": ["ok"]}, threshold=0.9)
    assert three.classify("ok") == ("a", pytest.approx(1 / 3))  # read even below the threshold


def test_similarity_tie_goes_to_the_label_that_sorts_first() -> None:
    table = {"z.greet": ["good morning"], "m.greet": ["good morning"], "q.other": ["pay now"]}
    clf = ExampleClassifier(dict(reversed(table.items())))
    scores = clf.scores("good mornin")
    assert scores["z.greet"] == scores["m.greet"] > 0
    assert clf.classify("good mornin")[0] == "m.greet"


def test_same_table_in_another_order_gives_the_same_answers() -> None:
    one = ExampleClassifier(BAKERY)
    other = ExampleClassifier(dict(reversed(BAKERY.items())))
    for text in ["chocolate cake plz", "yess", "weather", "is it jupiter?", "some cookiez"]:
        assert one.classify(text) == other.classify(text)


# --- the interface ---------------------------------------------------------------------------

def test_example_classifier_is_an_nlu(bakery: ExampleClassifier) -> None:
    assert isinstance(bakery, Nlu)

    class Always:
        def classify(self, text: str) -> tuple[str | None, float]:
            return "answer.yes", 0.9

    assert isinstance(Always(), Nlu)


def test_empty_table_never_classifies_and_never_loads_scikit_learn() -> None:
    code = (
        "import sys\n"
        "from dmpl_core.nlu import ExampleClassifier\n"
        "for table in ({}, {'a': []}):\n"
        "    clf = ExampleClassifier(table)\n"
        "    assert clf.classify('anything') == (None, 0.0), clf.classify('anything')\n"
        "    assert clf.classify('') == (None, 0.0)\n"
        "assert 'sklearn' not in sys.modules\n"
    )
    root = Path(__file__).resolve().parents[2]
    done = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True,
                          timeout=60, check=False)
    assert done.returncode == 0, done.stderr


def test_classifier_for_shares_one_classifier_per_table() -> None:
    first = classifier_for({"answer.yes": ["yes"], "answer.no": ["no"]})
    again = classifier_for({"answer.no": ["no"], "answer.yes": ["yes"]})
    assert first is again
    assert classifier_for({"answer.yes": ["yes"], "answer.no": ["no"]}, threshold=0.9) is not first


def test_query_vectors_match_scikit_learn_for_known_features() -> None:
    """The fast query path computes the same cosine as TfidfVectorizer.transform."""
    from sklearn.feature_extraction.text import TfidfVectorizer

    from dmpl_core._nlu_index import ExampleIndex, _clean

    texts = ["a chocolate cake", "vanilla please", "some cookies please"]
    index = ExampleIndex(texts, [0, 1, 2], 3, char_weight=1.0, nearest_weight=1.0)
    vec = TfidfVectorizer(analyzer="char_wb", ngram_range=(2, 4), sublinear_tf=True,
                          preprocessor=_clean)
    matrix = vec.fit_transform(texts)
    query = "Cookies, please!"  # every n-gram of it occurs in the examples
    expected = (matrix @ vec.transform([query]).T).toarray().ravel()
    assert np.allclose(index.label_scores(query), expected)


# --- bad input -------------------------------------------------------------------------------

def test_non_string_example_names_the_intent() -> None:
    with pytest.raises(ValidationError) as caught:
        ExampleClassifier({"answer.yes": ["yes", 5], "answer.no": ["no"]})  # type: ignore[list-item]
    assert isinstance(caught.value, DmplError)
    [issue] = caught.value.issues
    assert issue.pointer == "/answer.yes/1"
    assert '"answer.yes"' in issue.message and "number" in issue.message
    assert "answer.yes" in str(caught.value)


@pytest.mark.parametrize(("table", "pointer", "words"), [
    ({"answer.yes": "yes"}, "/answer.yes", "list"),
    ({"answer.yes": [["yes"]]}, "/answer.yes/0", "list"),
    ({"a/b~c": [None]}, "/a~1b~0c/0", "null"),
    ({"": ["x"]}, "/", "name"),
    ({3: ["x"]}, "/3", "name"),
    (["yes"], "", "object"),
])
def test_bad_tables_are_located(table: object, pointer: str, words: str) -> None:
    with pytest.raises(ValidationError) as caught:
        ExampleClassifier(table)  # type: ignore[arg-type]
    assert caught.value.issues[0].pointer == pointer
    assert words in caught.value.issues[0].message.lower()


@pytest.mark.parametrize("threshold", [-0.1, 1.5, True, "0.5", float("nan")])
def test_bad_threshold(threshold: object) -> None:
    with pytest.raises(DmplError, match="threshold"):
        ExampleClassifier(BAKERY, threshold=threshold)  # type: ignore[arg-type]


def test_non_text_input_is_a_clear_error(bakery: ExampleClassifier) -> None:
    with pytest.raises(DmplError, match="must be text"):
        bakery.classify(42)  # type: ignore[arg-type]


def test_duplicate_examples_across_intents_warn() -> None:
    issues = intent_issues({"b": ["Hello"], "a": ["hello "]})
    [warning] = issues
    assert warning.severity == "warning" and warning.code == "duplicate_example"
    assert warning.pointer == "/intents/b/0"
    assert '"a"' in warning.message


def test_empty_examples_warn_and_are_skipped() -> None:
    [warning] = intent_issues({"answer.yes": ["yes", "  "]})
    assert (warning.pointer, warning.severity, warning.code) == (
        "/intents/answer.yes/1", "warning", "empty_example")
    clf = ExampleClassifier({"answer.yes": ["yes", "  "], "answer.no": [""]})
    assert clf.classify("yes") == ("answer.yes", 1.0)
    assert clf.classify("") == (None, 0.0)
    assert clf.classify("   ") == (None, 0.0)


def test_intents_from_document() -> None:
    doc = {"dmpl": "1.0", "intents": {"answer.yes": ["yes"]}, "main": {"@act": "`hi`"}}
    assert intents_from_document(doc) == {"answer.yes": ["yes"]}
    assert intents_from_document({"dmpl": "1.0", "main": {"@act": "`hi`"}}) == {}
    assert intents_from_document({"@act": "`hi`"}) == {}
    with pytest.raises(ValidationError) as caught:
        intents_from_document({"dmpl": "1.0", "intents": {"answer.yes": [True]}, "main": {}})
    assert caught.value.issues[0].pointer == "/intents/answer.yes/0"


def test_repeated_utterances_get_the_first_answer_whatever_came_between() -> None:
    table = {"order.cake": ["I would like a cake", "a cake please"],
             "ask.flavors": ["what flavors do you have", "which flavours are there"]}
    texts = ["I'd like a cak", "  WHAT flavors have you ", "a cake, please!", "the weather"]
    first = [ExampleClassifier(table).classify(t) for t in texts]  # fresh each time
    shared = ExampleClassifier(table)
    for _ in range(3):
        for text, expected in zip(texts, first, strict=True):
            assert shared.classify(text) == expected
            assert shared.classify(text.upper()) == expected  # cached by normalised text
