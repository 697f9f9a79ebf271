"""A document's own NLU threshold: ``"nlu": {"threshold": t}`` (§7.1), validated and used."""

from __future__ import annotations

from typing import Any

import jsonschema
import pytest

from dmpl_core.errors import ValidationError
from dmpl_core.nlu import DEFAULT_THRESHOLD, ExampleClassifier
from dmpl_core.program import load_program
from dmpl_core.schema import load_schema
from dmpl_core.session import Session
from dmpl_core.textsyntax import format_document
from dmpl_core.validation import validate

INTENTS = {"answer.yes": ["yes please", "sure thing"], "answer.no": ["no thanks"]}
BETWEEN = "yeah sure"  # scores about 0.39 for answer.yes: an intent at 0.3, none at 0.5


def _document(nlu: Any = None) -> dict[str, Any]:
    """Says the intent of each input, or "none" when the NLU gave it none."""
    doc: dict[str, Any] = {
        "dmpl": "1.0",
        "intents": INTENTS,
        "main": {"await": ["input"], "@fork": [
            {"if": ["==", ["get", "`intent`", "_input"], None], "@act": "`none`"},
            {"@act": ["get", "`intent`", "_input"]},
        ]},
    }
    if nlu is not None:
        doc["nlu"] = nlu
    return doc


def _heard(doc: dict[str, Any], text: str, **kwargs: Any) -> list[Any]:
    session = Session(load_program(doc), **kwargs)
    session.start()
    return session.input(text=text).acts


def test_the_session_reads_the_documents_threshold() -> None:
    score = ExampleClassifier(INTENTS, threshold=0.0).classify(BETWEEN)[1]
    assert DEFAULT_THRESHOLD <= score < 0.5
    assert _heard(_document(), BETWEEN) == ["answer.yes"]
    assert _heard(_document({"threshold": 0.3}), BETWEEN) == ["answer.yes"]
    assert _heard(_document({"threshold": 0.5}), BETWEEN) == ["none"]
    assert _heard(_document({"threshold": 0.5}), "yes please") == ["answer.yes"]  # exact
    assert _heard(_document({}), BETWEEN) == ["answer.yes"]  # no setting: the default


def test_the_program_classifier_carries_the_threshold() -> None:
    assert load_program(_document({"threshold": 0.45})).classifier.threshold == 0.45
    assert load_program(_document({"threshold": 1})).nlu_threshold == 1.0
    assert load_program(_document()).classifier.threshold == DEFAULT_THRESHOLD


def test_an_explicit_nlu_still_wins() -> None:
    lenient = ExampleClassifier(INTENTS, threshold=0.1)
    assert _heard(_document({"threshold": 0.5}), BETWEEN, nlu=lenient) == ["answer.yes"]
    strict = ExampleClassifier(INTENTS, threshold=0.9)
    assert _heard(_document({"threshold": 0.1}), BETWEEN, nlu=strict) == ["none"]


def test_the_threshold_survives_a_saved_session() -> None:
    program = load_program(_document({"threshold": 0.5}))
    session = Session(program)
    session.start()
    restored = Session.from_state(program, session.to_state())
    assert restored.input(text=BETWEEN).acts == ["none"]


def _errors(nlu: Any) -> list[tuple[str, str, str | None]]:
    return [(i.pointer, i.code, i.suggestion) for i in validate(_document(nlu)).errors]


@pytest.mark.parametrize("value", [0, 0.0, 0.25, 1, 1.0])
def test_thresholds_from_0_to_1_are_valid(value: float) -> None:
    report = validate(_document({"threshold": value}))
    assert report.valid, report.errors


@pytest.mark.parametrize(("value", "suggestion"), [
    (1.5, "1"), (-0.2, "0"), (30, "0.3"), (101, "1"), (2.5, "1"),
])
def test_a_threshold_outside_0_to_1_is_an_error(value: float, suggestion: str) -> None:
    assert _errors({"threshold": value}) == [("/nlu/threshold", "bad_threshold", suggestion)]
    [issue] = validate(_document({"threshold": value})).errors
    assert "from 0 to 1" in issue.message and repr(value) in issue.message


def test_a_percentage_is_suggested_as_a_share() -> None:
    [issue] = validate(_document({"threshold": 40})).errors
    assert "If you meant 40 %, write 0.4." in issue.message


@pytest.mark.parametrize(("value", "suggestion"), [
    ("0.4", "0.4"), ("40%", "0.4"), ("high", "0.3"), (True, "0.3"), (None, "0.3"),
    ([0.3], "0.3"),
])
def test_a_threshold_that_is_not_a_number_is_an_error(value: Any, suggestion: str) -> None:
    assert _errors({"threshold": value}) == [("/nlu/threshold", "bad_type", suggestion)]
    [issue] = validate(_document({"threshold": value})).errors
    assert "must be a number from 0 to 1" in issue.message


def test_nlu_must_be_an_object_with_known_keys() -> None:
    assert _errors(0.4) == [("/nlu", "bad_type", '{"threshold": 0.3}')]
    assert _errors({"treshold": 0.4}) == [("/nlu", "unknown_key", "threshold")]
    [issue] = validate(_document({"treshold": 0.4})).errors
    assert 'Did you mean "threshold"?' in issue.message


def test_a_non_finite_threshold_is_not_json() -> None:
    assert _errors({"threshold": float("nan")}) == [("/nlu/threshold", "not_json", None)]


def test_a_misspelt_document_key_suggests_nlu() -> None:
    doc = _document()
    doc["NLU"] = {"threshold": 0.4}
    [issue] = validate(doc).errors
    assert (issue.pointer, issue.code, issue.suggestion) == ("", "unknown_key", "nlu")


def test_load_program_refuses_a_bad_threshold() -> None:
    with pytest.raises(ValidationError) as info:
        load_program(_document({"threshold": 2}))
    assert info.value.issues[0].pointer == "/nlu/threshold"


def test_the_schema_knows_nlu() -> None:
    schema = load_schema()
    check = jsonschema.Draft202012Validator(schema)
    assert check.is_valid(_document({"threshold": 0.4}))
    assert not check.is_valid(_document({"threshold": 1.5}))
    assert not check.is_valid(_document({"threshold": "0.4"}))
    assert not check.is_valid(_document({"treshold": 0.4}))
    nlu = schema["$defs"]["document"]["properties"]["nlu"]
    assert nlu["properties"]["threshold"]["default"] == DEFAULT_THRESHOLD


def test_the_text_formatter_refuses_nlu_by_pointer() -> None:
    doc = {"dmpl": "1.0", "nlu": {"threshold": 0.4},
           "main": {"scheme": {"depth": 3}, "@fork": [{"@act": "`hi`"}]}}
    with pytest.raises(ValidationError) as info:
        format_document(doc)
    [issue] = info.value.issues
    assert (issue.pointer, issue.code) == ("/nlu", "not_text_syntax")
    assert "threshold" in issue.message
