"""The shipped JSON Schema: loadable, accepts the valid programs, rejects structural errors."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpl_core.errors import ValidationError
from dmpl_core.program import load_program
from dmpl_core.schema import SCHEMA_PATH, load_schema
from dmpl_core.validation import validate

DATA = Path(__file__).parent / "data"
INVALID = json.loads((DATA / "validation_invalid_programs.json").read_text())["cases"]
VALID = json.loads((DATA / "validation_valid_programs.json").read_text())["programs"]

# the checks that need the whole document or arithmetic beyond a schema (docs/validation.md)
BEYOND_SCHEMA = {"missing-component", "use-missing-component"}

VALIDATOR = jsonschema.Draft202012Validator(load_schema())


def accepts(program: Any) -> bool:
    return bool(VALIDATOR.is_valid(program))


def test_schema_is_a_valid_draft_2020_12_schema_with_editor_metadata() -> None:
    schema = load_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["$id"] and schema["title"] and schema["description"]
    statement = schema["$defs"]["statement"]
    for key, prop in statement["properties"].items():
        assert prop.get("description") or prop.get("$ref"), key


def test_schema_ships_inside_the_package() -> None:
    assert SCHEMA_PATH.parent.name == "schema" and SCHEMA_PATH.parent.parent.name == "dmpl_core"
    assert json.loads(SCHEMA_PATH.read_text(encoding="utf-8")) == load_schema()
    first = load_schema()
    first["title"] = "changed"
    assert load_schema()["title"] != "changed"


@pytest.mark.parametrize("name", sorted(VALID))
def test_schema_accepts_every_conformance_program(name: str) -> None:
    errors = list(VALIDATOR.iter_errors(VALID[name]))
    assert errors == [], errors[0].message if errors else ""


@pytest.mark.parametrize("case", INVALID, ids=[c["name"] for c in INVALID])
def test_schema_rejects_structurally_invalid_programs(case: dict[str, Any]) -> None:
    assert accepts(case["program"]) is (case["name"] in BEYOND_SCHEMA)


@pytest.mark.parametrize(
    "program",
    [
        {"@act": "`x`", "once": "yes"},
        {"@do": {"@act": "`x`"}},
        {"@act": "`x`", "val": 1},
        {"@fork": [{"@act": "`x`"}], "scheme": {"depth": -1}},
        {"@fork": [{"@act": "`x`"}], "scheme": {"greedy": False}},
        {"@fork": [{"@act": "`x`"}], "scheme": {"mcts": {"iterations": 3}}},
        {"@def": ["", "`f`"], "val": 3},
        {"@set": "`a`", "val": ["+", []]},
        {"dmpl": "1.0", "main": {"@pop": 1}, "utility": [{"fluent": "x", "points": []}]},
        {"dmpl": "1.0", "main": {"@pop": 1}, "intents": {"yes": "yes"}},
        {"dmpl": "1.0", "main": {"@pop": 1}, "preferences": [{"prefer": {}}]},
        {"dmpl": "1.0", "main": {"@pop": 1}, "nlu": {"threshold": 1.5}},
        {"dmpl": "1.0", "main": {"@pop": 1}, "nlu": {"threshold": "0.4"}},
        {"dmpl": "1.0", "main": {"@pop": 1}, "nlu": {"level": 1}},
        {"dmpl": "2.0", "main": {"@pop": 1}},
        {"main": {"@pop": 1}},
        [{"@act": "`x`"}],
    ],
)
def test_schema_rejects_what_the_validator_rejects(program: Any) -> None:
    assert not validate(program).valid
    assert not accepts(program)


@pytest.mark.parametrize(
    "program",
    [
        {"dmpl": "1.0", "main": {"@run": "`Nope`"}},
        {"@do": [{"id": "a", "@pop": 1}, {"id": "a", "@pop": 2}]},
        {"dmpl": "1.0", "fluents": {"x": 0}, "main": {"@pop": 1},
         "utility": [{"fluent": "x", "points": [[1, 0], [0, 1]]}]},
        {"@do": [{"@hop": 2.0}]},
    ],
    ids=["missing-component", "duplicate-id", "points-order", "integral-float-hop"],
)
def test_semantic_errors_beyond_the_schema(program: Any) -> None:
    assert accepts(program)
    assert not validate(program).valid


SCALARS = (st.none() | st.booleans() | st.integers(-2, 3) | st.floats(-2, 3)
           | st.sampled_from(["x", "`x`", "", "`C`", "input"]))
EXPR = st.recursive(SCALARS, lambda kids: st.lists(kids, max_size=3)
                    | st.dictionaries(st.sampled_from(["`k`", "k"]), kids, max_size=2),
                    max_leaves=8)
SCHEMES = st.sampled_from([{"depth": 2}, {"greedy": True}, {"random": True}, {"deep": 1},
                           {"depth": 0}, {"mcts": {"iterations": 2, "depth": 1}}, {}])


def statements() -> st.SearchStrategy[Any]:
    """Mostly well-formed statements, with now and then a wrong type or a stray key."""
    def build(kids: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
        effect = st.one_of(
            st.fixed_dictionaries({"@act": EXPR}),
            st.fixed_dictionaries({"@set": EXPR}, optional={"val": EXPR}),
            st.fixed_dictionaries({"@def": EXPR}, optional={"val": kids}),
            st.fixed_dictionaries({"@run": EXPR}, optional={"args": EXPR}),
            st.fixed_dictionaries({"@pop": EXPR}),
            st.fixed_dictionaries({"@hop": st.integers(-1, 3) | SCALARS}),
            st.fixed_dictionaries({"@do": st.lists(kids, max_size=3)}),
            st.fixed_dictionaries({"@fork": st.lists(kids, max_size=3)},
                                  optional={"scheme": SCHEMES}),
        )
        extras = st.fixed_dictionaries({}, optional={
            "if": EXPR, "await": EXPR, "once": st.booleans() | SCALARS,
            "id": st.sampled_from(["a", "b"]) | SCALARS, "note": st.just("n") | SCALARS,
            "val": EXPR, "scheme": SCHEMES, "@pop": EXPR, "@akt": EXPR,
        })
        return st.tuples(effect, extras).map(lambda t: {**t[1], **t[0]})
    return st.recursive(st.fixed_dictionaries({"@act": EXPR}), build, max_leaves=10)


@settings(max_examples=300, deadline=None)
@given(statements())
def test_what_the_validator_accepts_the_schema_and_the_compiler_accept(program: Any) -> None:
    report = validate(program)
    if report.valid:
        assert accepts(program), program
        load_program(program)
    else:
        with pytest.raises(ValidationError) as info:
            load_program(program)
        assert info.value.issues == report.errors


RULES = st.one_of(
    st.fixed_dictionaries({"reward": EXPR}, optional={"if": EXPR}),
    st.fixed_dictionaries({"fluent": st.sampled_from(["x", "", "`x`"]),
                           "points": st.lists(st.tuples(st.integers(-3, 3), st.floats(-2, 2))
                                              .map(list), max_size=3)}),
    st.dictionaries(st.sampled_from(["if", "reward", "fluent", "points", "x"]), EXPR,
                    max_size=2),
)


def documents() -> st.SearchStrategy[Any]:
    return st.fixed_dictionaries(
        {"dmpl": st.sampled_from(["1.0", "1.0", "1.0", "2"]), "main": statements()},
        optional={
            "name": st.just("n") | SCALARS,
            "fluents": st.dictionaries(st.sampled_from(["x", "y"]), EXPR, max_size=2),
            "utility": st.lists(RULES, max_size=3),
            "preferences": st.lists(st.fixed_dictionaries(
                {"prefer": st.just({"x": 1}), "over": st.just({"x": 0}) | SCALARS}), max_size=2),
            "intents": st.dictionaries(st.sampled_from(["yes", "no"]),
                                       st.lists(st.just("yes") | SCALARS, max_size=2),
                                       max_size=2),
            "components": st.dictionaries(st.sampled_from(["C", "D", ""]), statements(),
                                          max_size=2),
            "nlu": st.fixed_dictionaries({}, optional={
                "threshold": st.floats(-0.5, 1.5) | st.integers(-1, 2) | SCALARS,
                "treshold": st.just(0.4)}) | SCALARS,
        })


@settings(max_examples=200, deadline=None)
@given(documents())
def test_documents_the_validator_accepts_the_schema_and_the_compiler_accept(
        program: Any) -> None:
    report = validate(program)
    if report.valid:
        assert accepts(program), program
        load_program(program)
    else:
        with pytest.raises(ValidationError):
            load_program(program)
