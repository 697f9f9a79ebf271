"""Writer warnings (issue 9): empty say, exact words that are no intent, a check before a wait."""

from __future__ import annotations

import json
from typing import Any

from dmpl_core import load_program, validate
from dmpl_core.session import Session


def doc(main: Any, intents: dict[str, list[str]] | None = None) -> dict[str, Any]:
    d: dict[str, Any] = {"dmpl": "1.0", "main": main}
    if intents is not None:
        d["intents"] = intents
    return d


def warnings(program: Any, code: str) -> list[Any]:
    report = validate(program)
    assert report.valid, report.errors
    return [w for w in report.warnings if w.code == code]


def merge(target: Any, patch: Any) -> Any:
    """RFC 7386, for applying a suggestion the way the studio does."""
    if not isinstance(patch, dict):
        return patch
    out = dict(target) if isinstance(target, dict) else {}
    for k, v in patch.items():
        if v is None:
            out.pop(k, None)
        else:
            out[k] = merge(out.get(k), v)
    return out


def test_empty_say_is_flagged_at_its_act() -> None:
    program = doc({"@do": [{"@act": "`Hi`"}, {"@act": "``"}, {"@act": "`   `", "await": ["input"]}]})
    got = warnings(program, "empty_say")
    assert [w.pointer for w in got] == ["/main/@do/1/@act", "/main/@do/2/@act"]
    assert "empty bubble" in got[0].message
    assert warnings(doc({"@act": "`Hello`"}), "empty_say") == []


def test_words_that_are_no_intent_are_flagged_with_a_make_it_an_intent_patch() -> None:
    intents = {"yes": ["yes", "sure"]}
    program = doc({"await": ["input"], "@fork": [
        {"if": ["input", "`yes`"], "@act": "`Good`"},        # an intent
        {"if": ["input", "`Sure`"], "@act": "`Good`"},       # an example (after case folding)
        {"if": ["input", "`small please`"], "@act": "`Small`"},
    ]}, intents)
    got = warnings(program, "input_not_intent")
    assert [w.pointer for w in got] == ["/main/@fork/2/if/1"]
    assert "small please" in got[0].message
    assert got[0].suggestion is not None
    fixed = merge(program, json.loads(got[0].suggestion))
    assert fixed["intents"] == {"yes": ["yes", "sure"], "small please": ["small please"]}
    assert warnings(fixed, "input_not_intent") == []


def test_made_intent_understands_other_wordings() -> None:
    program = doc({"await": ["input"], "@fork": [
        {"if": ["input", "`small please`"], "@act": "`Small`"},
        {"@act": "`Sorry?`"},
    ]}, {"yes": ["yes"]})
    (w,) = warnings(program, "input_not_intent")
    fixed = merge(program, json.loads(w.suggestion or "null"))
    fixed["intents"]["small please"].append("a small one")
    s = Session(load_program(fixed), seed=1)
    s.start()
    assert list(s.input("a small one please").acts) == ["Small"]


def test_exact_words_are_fine_without_any_intents() -> None:
    # The W3C form and documents without an intents table match words by design (§7.1).
    bare = {"await": ["input"], "if": ["input", "`go`"], "@act": "`Going`"}
    assert warnings(bare, "input_not_intent") == []
    assert warnings(doc({"await": ["input"], "@fork": [{"if": ["input", "`go`"], "@act": "`x`"}]}),
                    "input_not_intent") == []


def test_condition_before_wait_offers_the_other_order() -> None:
    step = {"if": ["input", "`yes`"], "await": ["input"], "@act": "`Great`", "note": "n"}
    program = doc({"@do": [{"@act": "`Ready?`"}, step]}, {"yes": ["yes"]})
    (w,) = warnings(program, "condition_before_wait")
    assert w.pointer == "/main/@do/1"
    other = json.loads(w.suggestion or "null")
    assert other == {"await": ["input"], "note": "n", "@do": [{"if": ["input", "`yes`"], "@act": "`Great`"}]}
    fixed = doc({"@do": [{"@act": "`Ready?`"}, other]}, {"yes": ["yes"]})
    assert warnings(fixed, "condition_before_wait") == []
    # In the other order the answer is what the condition sees.
    after = Session(load_program(fixed), seed=1)
    assert list(after.start().acts) == ["Ready?"]
    assert "Great" in list(after.input("yes").acts)


def test_a_condition_about_variables_before_a_wait_is_not_ambiguous() -> None:
    program = doc({"if": ["==", "x", None], "await": ["input"], "@set": "`x`", "val": 1})
    assert warnings(program, "condition_before_wait") == []
