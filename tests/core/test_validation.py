"""Static validation (§3.1, §8.1): every error kind, every warning, limits, JSON text."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpl_core.errors import Issue, ValidationError
from dmpl_core.program import load_program
from dmpl_core.session import Session
from dmpl_core.validation import ValidationReport, parse_json_text, validate

DATA = Path(__file__).parent / "data"
INVALID = json.loads((DATA / "validation_invalid_programs.json").read_text())["cases"]
VALID = json.loads((DATA / "validation_valid_programs.json").read_text())["programs"]


def doc(main: Any, **parts: Any) -> dict[str, Any]:
    return {"dmpl": "1.0", **parts, "main": main}


def only_error(program: Any) -> Issue:
    report = validate(program)
    assert len(report.errors) == 1, report.errors
    return report.errors[0]


def warnings_of(program: Any, code: str | None = None) -> list[Issue]:
    report = validate(program)
    assert report.valid, report.errors
    return [w for w in report.warnings if code is None or w.code == code]


# ---- the shared cases -----------------------------------------------------------------------


@pytest.mark.parametrize("case", INVALID, ids=[c["name"] for c in INVALID])
def test_invalid_programs_conformance(case: dict[str, Any]) -> None:
    report = validate(case["program"])
    assert not report.valid
    first = report.errors[0]
    assert first.pointer == case["pointer"], report.errors
    assert case["contains"].lower() in first.message.lower()


# programs the conformance suite runs that deliberately do what a warning is for
EXPECTED_WARNINGS = {
    "act-loops-until-budget": {("", "acts_without_await")},
    "interruption-greedy-handler-last": {("/@fork/1", "unreachable_branch")},
}


@pytest.mark.parametrize("name", sorted(VALID))
def test_conformance_programs_are_valid_without_false_warnings(name: str) -> None:
    report = validate(VALID[name])
    assert report.errors == []
    got = {(w.pointer, w.code) for w in report.warnings}
    assert got == EXPECTED_WARNINGS.get(name, set())


# ---- report shape ---------------------------------------------------------------------------


def test_report_to_json() -> None:
    report = validate({"@akt": "`x`"})
    out = report.to_json()
    assert out["valid"] is False
    assert out["errors"] == [
        {"pointer": "", "message": 'Unknown key "@akt" in this statement. Did you mean "@act"?',
         "suggestion": "@act", "code": "unknown_key"}
    ]
    assert out["warnings"] == []
    assert isinstance(report, ValidationReport)
    assert validate({"@act": "`x`", "await": ["input"]}).to_json() == {
        "valid": True, "errors": [], "warnings": []}


def test_warnings_have_warning_severity_and_errors_error() -> None:
    report = validate({"@do": [{"@act": "x"}, {"@hop": 0}]})
    assert {i.severity for i in report.errors} == {"error"}
    assert report.warnings and {i.severity for i in report.warnings} == {"warning"}


# ---- statement keys (§3.1) ------------------------------------------------------------------


def test_unknown_key_suggests_effect_and_no_second_error() -> None:
    err = only_error({"@fork": [{"@akt": "`x`"}]})
    assert (err.pointer, err.code, err.suggestion) == ("/@fork/0", "unknown_key", "@act")
    assert err.message == 'Unknown key "@akt" in this statement. Did you mean "@act"?'


def test_unknown_key_without_near_miss_lists_the_keys() -> None:
    report = validate({"@act": "`x`", "colour": "red"})
    (err,) = report.errors
    assert err.pointer == "" and err.suggestion is None
    assert '"colour"' in err.message and "@act" in err.message and "await" in err.message


def test_unknown_flag_near_miss() -> None:
    err = only_error({"@act": "`x`", "awiat": ["input"]})
    assert err.suggestion == "await"


def test_unknown_key_and_missing_effect_without_suggestion() -> None:
    report = validate({"colour": 1})
    assert {e.code for e in report.errors} == {"unknown_key", "no_effect"}


def test_no_effect() -> None:
    err = only_error({"if": True, "once": True})
    assert (err.pointer, err.code) == ("", "no_effect")
    assert "effect" in err.message and "@act" in err.message


def test_two_effects_named_in_message() -> None:
    err = only_error({"@do": [{"@act": "`x`", "@pop": 1}]})
    assert err.pointer == "/@do/0" and err.code == "many_effects"
    assert '"@act"' in err.message and '"@pop"' in err.message


@pytest.mark.parametrize(
    ("stmt", "modifier"),
    [
        ({"@act": "`x`", "val": 1}, "val"),
        ({"@act": "`x`", "args": ["", 1]}, "args"),
        ({"@pop": 1, "import": ["", "`a`"]}, "import"),
        ({"@do": [], "scheme": {"depth": 2}}, "scheme"),
        ({"@use": "`C`", "args": ["", 1]}, "args"),
    ],
)
def test_modifier_without_its_effect(stmt: dict[str, Any], modifier: str) -> None:
    program = doc(stmt, components={"C": {"@pop": 1}})
    report = validate(program)
    assert [(e.pointer, e.code) for e in report.errors] == [("/main", "stray_modifier")]
    assert f'"{modifier}"' in report.errors[0].message


@pytest.mark.parametrize("effect", ["@set", "@def"])
def test_effect_without_required_val(effect: str) -> None:
    err = only_error({"@do": [{effect: ["", "`a`"]}]})
    assert (err.pointer, err.code) == ("/@do/0", "missing_modifier")
    assert '"val"' in err.message


def test_statement_must_be_object() -> None:
    err = only_error({"@do": ["`hello`", {"@act": "`x`"}]})
    assert (err.pointer, err.code) == ("/@do/0", "not_a_statement")
    assert err.suggestion == '{"@act": "`hello`"}'
    assert "a string" in err.message


@pytest.mark.parametrize("key", ["@do", "@fork"])
def test_do_and_fork_take_lists(key: str) -> None:
    err = only_error({key: {"@act": "`x`"}})
    assert (err.pointer, err.code) == (f"/{key}", "bad_type")
    assert "Wrap" in err.message


def test_nested_pointers() -> None:
    program = doc({"@fork": [{"@act": "`a`"}, {"if": True, "@fork": [
        {"@act": "`b`"}, {"@do": [{"@hop": 1}, {"@hop": -2}]}]}]})
    err = only_error(program)
    assert err.pointer == "/main/@fork/1/@fork/1/@do/1/@hop"


def test_once_must_be_boolean_note_and_id_strings() -> None:
    report = validate({"@act": "`x`", "once": "yes", "note": 3, "id": 7})
    assert sorted((e.pointer, e.code) for e in report.errors) == [
        ("/id", "bad_type"), ("/note", "bad_type"), ("/once", "bad_type")]


def test_duplicate_ids() -> None:
    program = doc({"@do": [{"id": "ask", "@act": "`a`"}, {"id": "ask", "@act": "`b`"}]},
                  components={"C": {"id": "solo", "@pop": 1}})
    err = only_error(program)
    assert (err.pointer, err.code) == ("/main/@do/1/id", "duplicate_id")
    assert "/main/@do/0" in err.message


# ---- @hop ------------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, False, "`x`", None, [""], 2.0])
def test_hop_must_be_positive_integer(bad: Any) -> None:
    err = only_error({"@do": [{"@hop": bad}]})
    assert (err.pointer, err.code) == ("/@do/0/@hop", "bad_hop")


def test_hop_integral_float_suggests_integer() -> None:
    assert only_error({"@do": [{"@hop": 2.0}]}).suggestion == "2"


def test_hop_positive_integer_is_fine() -> None:
    assert validate({"@do": [{"@do": [{"@hop": 2}]}]}).valid


# ---- schemes (§6.2) -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "scheme",
    [
        {"greedy": True},
        {"depth": 1},
        {"depth": 6},
        {"random": True},
        {"mcts": {"iterations": 100, "depth": 3}},
        {"mcts": {"iterations": 1, "depth": 1, "time_ms": 0.5, "exploration": 0}},
    ],
)
def test_valid_schemes(scheme: dict[str, Any]) -> None:
    assert validate({"@fork": [{"@act": "`x`"}], "scheme": scheme}).valid


@pytest.mark.parametrize(
    ("scheme", "pointer", "suggestion"),
    [
        ({"deep": 3}, "/scheme", "depth"),
        ({"gready": True}, "/scheme", "greedy"),
        ({"mtcs": {"iterations": 1, "depth": 1}}, "/scheme", "mcts"),
        ({}, "/scheme", None),
        ({"depth": 2, "greedy": True}, "/scheme", None),
        ("greedy", "/scheme", None),
        ({"depth": -1}, "/scheme", None),
        ({"depth": 1, "model": []}, "/scheme", None),
        ({"depth": 1, "model": [[{"x": 0}]]}, "/scheme", None),
        ({"depth": 1, "idle": "no"}, "/scheme", None),
        ({"greedy": True, "idle": False}, "/scheme", None),
        ({"random": True, "model": [[{"x": 0}, {"x": 1}]]}, "/scheme", None),
        ({"mcts": {"iterations": 1, "depth": 1}, "model": [[{"x": 0}, {"x": 1}]]},
         "/scheme", None),
        ({"model": [[{"x": 0}, {"x": 1}]]}, "/scheme", None),
        ({"depth": 1, "modle": [[{"x": 0}, {"x": 1}]]}, "/scheme", "model"),
        ({"`depth`": -1}, "/scheme", None),
        ({"`depth`": 1, "`idle`": 0}, "/scheme", None),
        ({"`deep`": 1}, "/scheme", "depth"),
        (["", 1], "/scheme", None),
        ({"depth": 2.5}, "/scheme", None),
        ({"depth": True}, "/scheme", None),
        ({"greedy": False}, "/scheme", None),
        ({"random": 1}, "/scheme", None),
        ({"mcts": {"iterations": 10}}, "/scheme", None),
        ({"mcts": {"iterations": 10, "depth": 2, "iteration": 3}}, "/scheme", "iterations"),
        ({"mcts": {"iterations": 0, "depth": 2}}, "/scheme", None),
        ({"mcts": {"iterations": 1, "depth": 2, "time_ms": 0}}, "/scheme", None),
        ({"mcts": {"iterations": 1, "depth": 2, "exploration": -1}},
         "/scheme", None),
        ({"mcts": [1]}, "/scheme", None),
    ],
)
def test_invalid_schemes(scheme: Any, pointer: str, suggestion: str | None) -> None:
    err = only_error({"@fork": [{"@act": "`x`"}], "scheme": scheme})
    assert (err.pointer, err.code, err.suggestion) == (pointer, "bad_scheme", suggestion)


@pytest.mark.parametrize(
    ("scheme", "named"),
    [({"depth": -1}, "depth"), ({"depth": 1, "idle": 1}, "idle"),
     ({"depth": 1, "model": 3}, "model"), ({"greedy": True, "idle": True}, "idle"), ({"greedy": False}, "greedy"),
     ({"mcts": {"iterations": 0, "depth": 2}}, "iterations"),
     ({"mcts": {"iterations": 1, "depth": 2, "time_ms": -1}}, "time_ms"),
     ({"mcts": {"iterations": 1, "depth": 2, "exploration": "a"}}, "exploration")],
)
def test_scheme_errors_name_the_bad_part(scheme: Any, named: str) -> None:
    assert f'"{named}"' in only_error({"@fork": [], "scheme": scheme}).message


def test_unknown_scheme_names_the_key() -> None:
    err = only_error({"@fork": [{"@act": "`x`"}], "scheme": {"deep": 3}})
    assert '"deep"' in err.message and '"depth"' in err.message


# ---- components -----------------------------------------------------------------------------


def test_run_missing_component_with_near_miss() -> None:
    program = doc({"@run": "`Questoin`"}, components={"Question": {"@pop": 1}})
    err = only_error(program)
    assert (err.pointer, err.code) == ("/main/@run", "missing_component")
    assert '"Questoin"' in err.message and err.suggestion == "`Question`"


def test_use_missing_component_suggests_math() -> None:
    program = doc({"@use": "`Math`"}, components={"Maths": {"@pop": 1}})
    err = only_error(program)
    assert err.pointer == "/main/@use" and err.suggestion == "`Maths`"


def test_bare_statement_has_no_components() -> None:
    err = only_error({"@run": "`Anything`"})
    assert "defines no components" in err.message


def test_computed_component_is_not_an_error() -> None:
    program = doc({"@do": [{"@set": "`c`", "val": "`Nope`"}, {"@run": "c"}]})
    assert validate(program).valid


def test_component_names_are_escaped_in_pointers() -> None:
    program = doc({"@run": "`a/b`", "args": ["", 1]}, components={"a/b": {"@hop": 0}})
    err = only_error(program)
    assert err.pointer == "/components/a~1b/@hop"


# ---- expressions ----------------------------------------------------------------------------


def test_empty_call_anywhere() -> None:
    err = only_error({"@act": ["+", "`a`", ["len", []]]})
    assert (err.pointer, err.code) == ("/@act/2/1", "empty_call")
    assert '[""]' in err.message


def test_empty_call_inside_dictionary() -> None:
    assert only_error({"@act": {"`k`": []}}).pointer == "/@act/`k`"


def test_empty_call_in_condition_and_await() -> None:
    report = validate({"if": [], "await": [], "@act": "`x`"})
    assert [e.pointer for e in report.errors] == ["/if", "/await"]


def test_def_body_is_a_statement() -> None:
    err = only_error({"@def": ["", "`f`", "`x`"], "val": {"@pop": "x", "@akt": 1}})
    assert (err.pointer, err.code, err.suggestion) == ("/val", "unknown_key", "@act")
    report = validate({"@def": ["", "`f`", "`x`"], "val": {"@pop": ["*", "x", "x"]}})
    assert report.valid


def test_def_body_must_be_a_statement() -> None:
    err = only_error({"@def": ["", "`f`"], "val": 3})
    assert (err.pointer, err.code) == ("/val", "not_a_statement")


def test_set_val_is_an_expression() -> None:
    assert validate({"@set": "`a`", "val": {"`k`": ["", 1, 2]}}).valid


def test_non_json_python_values() -> None:
    report = validate({"@act": ["+", (1, 2), {1, 2}]})
    assert [(e.pointer, e.code) for e in report.errors] == [
        ("/@act/1", "not_json"), ("/@act/2", "not_json")]
    assert validate({"@act": math.nan}).errors[0].code == "not_json"
    assert validate({"@act": {1: "`x`"}}).errors[0].code == "not_json"
    assert validate(object()).errors[0].code == "not_a_program"


def test_non_object_program() -> None:
    for bad in (None, 3, "`hi`", [], [{"@act": "`x`"}]):
        err = only_error(bad)
        assert (err.pointer, err.code) == ("", "not_a_program")


# ---- documents (§1.1) -------------------------------------------------------------------------


def test_document_unknown_key_near_miss() -> None:
    err = only_error({"dmpl": "1.0", "fluent": {}, "main": {"@act": "`x`", "await": True}})
    assert (err.pointer, err.code, err.suggestion) == ("", "unknown_key", "fluents")


def test_statement_key_at_document_level() -> None:
    err = only_error({"dmpl": "1.0", "@act": "`x`", "main": {"@pop": 1}})
    assert err.pointer == "" and "main" in err.message


def test_document_version() -> None:
    err = only_error({"dmpl": "2.0", "main": {"@pop": 1}})
    assert (err.pointer, err.suggestion) == ("/dmpl", "1.0")
    assert only_error({"dmpl": 1.0, "main": {"@pop": 1}}).pointer == "/dmpl"


def test_document_without_dmpl_key() -> None:
    err = only_error({"main": {"@pop": 1}, "fluents": {}})
    assert err.pointer == "" and '"dmpl"' in err.message


def test_document_field_types() -> None:
    report = validate({"dmpl": "1.0", "name": 1, "description": [], "fluents": [],
                       "utility": {}, "preferences": 3, "intents": [], "components": [],
                       "main": {"@pop": 1}})
    assert sorted(e.pointer for e in report.errors) == [
        "/components", "/description", "/fluents", "/intents", "/name", "/preferences",
        "/utility"]


def test_fluents_values_are_data_not_expressions() -> None:
    program = doc({"@act": "greeting", "await": True},
                  fluents={"greeting": "hello there", "empty": [], "nested": {"a": [[]]}})
    assert validate(program).to_json() == {"valid": True, "errors": [], "warnings": []}


def test_intents() -> None:
    program = doc({"@pop": 1}, intents={"yes": ["yes", "sure"], "no": "no", "maybe": ["", 3]})
    report = validate(program)
    assert [(e.pointer, e.code) for e in report.errors] == [
        ("/intents/no", "bad_type"), ("/intents/maybe/1", "bad_type")]


def test_utility_rules() -> None:
    ok = doc({"@pop": 1}, fluents={"x": 0, "done": False}, utility=[
        {"if": "done", "reward": 10}, {"reward": ["*", 2, "x"]},
        {"fluent": "x", "points": [[0, 0], [5, 1.5], [10, 2]]}, {"fluent": "done", "points": [[0, 1]]}])
    assert validate(ok).valid
    bad = doc({"@pop": 1}, fluents={"x": 0}, utility=[
        {"if": "x", "rewrd": 1},
        {"fluent": "x", "points": [[0, 0], [0, 1]]},
        {"fluent": "x", "points": []},
        {"fluent": "x", "points": [[0, "a"]]},
        {"reward": 1, "fluent": "x"},
        {"points": [[0, 1]]},
        3,
        {"if": [], "reward": 1},
    ])
    got = [(e.pointer, e.code) for e in validate(bad).errors]
    assert got == [
        ("/utility/0", "unknown_key"), ("/utility/0", "missing_key"),
        ("/utility/1/points/1", "bad_points"),
        ("/utility/2/points", "bad_points"),
        ("/utility/3/points/0", "bad_points"),
        ("/utility/4", "mixed_rule"),
        ("/utility/5", "missing_key"),
        ("/utility/6", "bad_type"),
        ("/utility/7/if", "empty_call"),
    ]
    assert validate(bad).errors[0].suggestion == "reward"


def test_preferences() -> None:
    program = doc({"@pop": 1}, preferences=[
        {"prefer": {"a": 1}, "over": {"a": 0}}, {"prefer": {"a": 1}}, {"prefer": 1, "over": {}},
        {"prefer": {}, "ovr": {}, "over": {}}])
    got = [(e.pointer, e.code, e.suggestion) for e in validate(program).errors]
    assert got == [("/preferences/1", "missing_key", None),
                   ("/preferences/2/prefer", "bad_type", None),
                   ("/preferences/3", "unknown_key", "over")]


def test_component_errors_point_into_components() -> None:
    program = doc({"@run": "`Ask`"}, components={"Ask": {"@do": [{"@set": "`a`"}]}})
    assert only_error(program).pointer == "/components/Ask/@do/0"


# ---- limits ---------------------------------------------------------------------------------


def _nested_do(depth: int) -> dict[str, Any]:
    stmt: dict[str, Any] = {"@act": "`x`"}
    for _ in range(depth):
        stmt = {"@do": [stmt]}
    return stmt


def test_depth_limit_statements() -> None:
    assert validate(_nested_do(98)).valid
    err = only_error(_nested_do(150))
    assert err.code == "too_deep" and "nested too deeply" in err.message
    assert err.pointer == "/@do/0" * 100


def test_depth_limit_expressions() -> None:
    expr: Any = 1
    for _ in range(500):
        expr = ["+", expr]
    err = only_error({"@act": expr})
    assert err.code == "too_deep"
    # the statement is level 1, its @act value level 2, ...: the reported node is level 101
    assert err.pointer == "/@act" + "/1" * 99


@pytest.mark.parametrize("depth", [10_000, 100_000])
def test_very_deep_json_does_not_crash(depth: int) -> None:
    data: Any = []
    for _ in range(depth):
        data = [data]
    report = validate({"@act": data})
    assert [e.code for e in report.errors] == ["too_deep"]
    nested: Any = {}
    for _ in range(depth):
        nested = {"a": nested}
    report = validate({"dmpl": "1.0", "fluents": {"f": nested}, "main": {"@pop": 1}})
    assert [e.code for e in report.errors] == ["too_deep"]


def test_cyclic_python_structure_is_reported_not_looped() -> None:
    loop: list[Any] = ["+"]
    loop.append(loop)
    assert [e.code for e in validate({"@act": loop}).errors] == ["too_deep"]


def test_size_limit() -> None:
    big = {"@act": "`" + "x" * (20 * 1024 * 1024) + "`"}
    err = only_error(big)
    assert err.code == "too_large" and "MB" in err.message
    assert validate({"@act": "`" + "x" * 1_000_000 + "`", "await": True}).valid


def test_issue_lists_are_capped() -> None:
    report = validate({"@do": [{"@hop": 0} for _ in range(700)]})
    assert len(report.errors) == 501
    assert report.errors[-1].code == "too_many_issues" and "200 more" in report.errors[-1].message


# ---- warnings: unbound symbols and probable literals ----------------------------------------


def test_unbound_symbol_with_case_and_hyphen_suggestion() -> None:
    program = {"@do": [{"@set": "`Wrong-Counter`", "val": 0},
                       {"await": True, "@act": ["+", 1, "wrong_counter"]}]}
    (w,) = warnings_of(program)
    assert (w.pointer, w.code, w.suggestion) == ("/@do/1/@act/2", "unbound_symbol",
                                                 "Wrong-Counter")
    assert "Did you mean" in w.message and w.severity == "warning"


def test_unknown_operator_suggests_builtin() -> None:
    (w,) = warnings_of({"await": True, "@act": ["lenn", "`abc`"]})
    assert (w.pointer, w.code, w.suggestion) == ("/@act/0", "unbound_symbol", "len")
    assert "operator" in w.message


def test_backticked_unknown_operator_is_warned() -> None:
    (w,) = warnings_of({"await": True, "@act": ["`sqaure`", 2]})
    assert w.code == "unbound_symbol" and w.pointer == "/@act/0"


def test_probably_literal_text() -> None:
    (w,) = warnings_of({"await": True, "@act": "Hello there"})
    assert (w.pointer, w.code, w.suggestion) == ("/@act", "probably_literal", "`Hello there`")
    (w,) = warnings_of({"await": True, "@act": "Hi!"})
    assert w.code == "probably_literal"


def test_plain_unbound_word_offers_backticks_in_message() -> None:
    (w,) = warnings_of({"await": True, "@act": "greeting"})
    assert w.code == "unbound_symbol" and "`greeting`" in w.message and w.suggestion is None


def test_set_name_without_backticks() -> None:
    (w,) = warnings_of({"await": True, "@set": "count", "val": 1})
    assert (w.pointer, w.code, w.suggestion) == ("/@set", "probably_literal", "`count`")
    (w,) = warnings_of({"await": True, "@set": ["", "`a`", "b"], "val": ["", 1, 2]})
    assert (w.pointer, w.suggestion) == ("/@set/2", "`b`")


def test_dictionary_key_without_backticks() -> None:
    (w,) = warnings_of({"await": True, "@act": {"text": "`hi`"}})
    assert (w.pointer, w.code, w.suggestion) == ("/@act/text", "probably_literal", "`text`")


def test_component_named_without_backticks() -> None:
    program = doc({"await": True, "@run": "Ask"}, components={"Ask": {"@pop": 1}})
    (w,) = warnings_of(program)
    assert (w.pointer, w.code, w.suggestion) == ("/main/@run", "probably_literal", "`Ask`")


def test_binding_forms_bind() -> None:
    program = doc({"@do": [
        {"@set": "`a`", "val": 1},
        {"@set": ["", "`b`", "`c`"], "val": ["", 1, 2]},
        {"@set": {"`d`": "`k`"}, "val": {"`k`": 3}},
        {"@def": ["", "`f`", "`p`", "`q`"], "val": {"@pop": ["+", "p", "q", "a"]}},
        {"@use": "`Lib`", "import": ["", "`g`"]},
        {"await": ["input"], "@act": ["", "a", "b", "c", "d", "fl", ["f", 1, 2], ["g", 3],
                                      "_args", "_input", "_return", ["map", "to_str", "b"],
                                      ["foldl", "+", 0, "c"], ["exists", "`zzz`"]]},
    ]}, fluents={"fl": 1}, components={"Lib": {"@def": ["", "`g`", "`x`"],
                                                "val": {"@pop": "x"}}})
    assert warnings_of(program) == []


def test_utility_reads_unset_variable() -> None:
    program = doc({"@act": "`x`", "await": True}, fluents={"score": 0}, utility=[
        {"fluent": "scroe", "points": [[0, 0]]}, {"if": "done", "reward": 1}])
    got = [(w.pointer, w.code, w.suggestion) for w in warnings_of(program)]
    assert got == [("/utility/0/fluent", "unbound_symbol", "score"),
                   ("/utility/1/if", "unbound_symbol", None)]


def test_statement_as_value() -> None:
    ws = warnings_of({"await": True, "@set": "`a`", "val": {"@act": "`x`"}})
    assert [w.code for w in ws] == ["statement_as_value", "probably_literal"]


# ---- warnings: unreachable, acts without await, impurity ------------------------------------


def test_unreachable_after_unconditional_branch() -> None:
    program = {"@fork": [{"if": "x", "@act": "`a`"}, {"@act": "`b`"}, {"@act": "`c`"},
                         {"if": True, "@act": "`d`"}], "await": True}
    ws = warnings_of({"@do": [{"@set": "`x`", "val": 1}, program]}, "unreachable_branch")
    assert [w.pointer for w in ws] == ["/@do/1/@fork/2", "/@do/1/@fork/3"]
    assert "/@do/1/@fork/1" in ws[0].message


def test_once_branch_does_not_shadow() -> None:
    program = {"await": True, "@fork": [{"once": True, "@act": "`a`"}, {"@act": "`b`"}]}
    assert warnings_of(program) == []


def test_planning_fork_branches_are_not_unreachable() -> None:
    for scheme in ({"depth": 2}, {"random": True}):
        program = {"await": True, "scheme": scheme, "@fork": [{"@act": "`a`"}, {"@act": "`b`"}]}
        assert warnings_of(program) == []
    greedy = {"await": True, "scheme": {"greedy": True}, "@fork": [{"@act": "`a`"},
                                                                   {"@act": "`b`"}]}
    assert [w.pointer for w in warnings_of(greedy)] == ["/@fork/1"]


@pytest.mark.parametrize("cond", [False, None, 0, 0.0, "``", {}, [""]])
def test_literal_false_condition(cond: Any) -> None:
    (w,) = warnings_of({"await": True, "@do": [{"if": cond, "@act": "`never`"}]})
    assert (w.pointer, w.code) == ("/@do/0/if", "unreachable_branch")


@pytest.mark.parametrize("cond", [True, 1, "`x`", ["", 1], [">", 2, 1]])
def test_other_conditions_are_not_flagged(cond: Any) -> None:
    assert warnings_of({"await": True, "@do": [{"if": cond, "@act": "`maybe`"}]}) == []


def test_acts_without_await() -> None:
    (w,) = warnings_of(doc({"@act": "`hi`"}))
    assert (w.pointer, w.code) == ("/main", "acts_without_await")
    assert "/main" in w.message


def test_acts_without_await_follows_runs() -> None:
    awaiting = doc({"@run": "`Ask`"}, components={"Ask": {"@act": "`q`", "await": ["input"]}})
    assert warnings_of(awaiting) == []
    silent = doc({"@run": "`Say`"}, components={"Say": {"@act": "`q`"}})
    assert [w.code for w in warnings_of(silent)] == ["acts_without_await"]
    # an await in a component main never runs does not help
    unused = doc({"@act": "`q`"}, components={"Other": {"await": True, "@pop": 1}})
    assert [w.code for w in warnings_of(unused)] == ["acts_without_await"]


@pytest.mark.parametrize(
    "program",
    [
        doc({"@act": "`hi`"}, utility=[{"reward": 1}]),
        doc({"if": ["input"], "@act": "`hi`"}),
        doc({"@act": ["get", "`text`", "_input"]}),
        doc({"once": True, "@act": "`hi`"}),
        doc({"@do": [{"@act": "`bye`"}, {"@pop": 0}]}),
        doc({"@do": [{"@set": "`c`", "val": "`X`"}, {"@run": "c"}]}),
        doc({"@set": "`a`", "val": 1}),
    ],
    ids=["utility", "input-test", "input-symbol", "once", "pop", "computed-run", "no-acts"],
)
def test_no_acts_without_await_warning(program: dict[str, Any]) -> None:
    assert [w for w in warnings_of(program) if w.code == "acts_without_await"] == []


def test_impure_operator_body() -> None:
    program = {"await": True, "@def": ["", "`f`"], "val": {"@do": [
        {"@act": "`x`"}, {"await": ["input"], "@pop": 1}, {"@run": "_args"}]}}
    ws = warnings_of(program, "impure_operator")
    assert [w.pointer for w in ws] == ["/val/@do/0", "/val/@do/1/await", "/val/@do/2"]


def test_impure_use_component() -> None:
    program = doc({"await": True, "@use": "`Lib`"}, components={"Lib": {"@do": [
        {"@act": "`hi`"}, {"@def": ["", "`f`"], "val": {"@pop": 1}}]}})
    (w,) = warnings_of(program, "impure_operator")
    assert w.pointer == "/components/Lib/@do/0" and "/main" in w.message


def test_operator_acts_are_not_program_acts() -> None:
    program = doc({"@def": ["", "`f`"], "val": {"@act": "`x`"}})
    assert [w.code for w in warnings_of(program)] == ["impure_operator"]


# ---- against the interpreter ----------------------------------------------------------------


def _run_start(program: Any) -> dict[str, Any]:
    turn = Session(load_program(program), seed=0).start()
    return {"events": turn.events, "trace": turn.trace}


def test_impure_operator_warning_is_a_runtime_purity_error() -> None:
    program = {"@do": [{"@def": ["", "`f`"], "val": {"@act": "`x`"}}, {"@act": ["f"]},
                       {"await": ["input"], "@pop": None}]}
    assert [w.code for w in warnings_of(program)] == ["impure_operator"]
    errors = [e for e in _run_start(program)["events"] if e["type"] == "error"]
    assert [e["code"] for e in errors] == ["purity_error"]


def test_impure_use_warning_is_a_runtime_purity_error() -> None:
    program = doc({"@do": [{"@use": "`L`"}, {"await": ["input"], "@pop": None}]},
                  components={"L": {"@act": "`hi`"}})
    assert [w.code for w in warnings_of(program)] == ["impure_operator"]
    errors = [e for e in _run_start(program)["events"] if e["type"] == "error"]
    assert [e["code"] for e in errors] == ["purity_error"]


def test_static_unbound_warning_matches_the_runtime_one() -> None:
    program = {"@do": [{"@act": "greeting"}, {"await": ["input"], "@pop": None}]}
    (w,) = warnings_of(program)
    runtime = [t for t in _run_start(program)["trace"] if t.get("code") == "unbound_symbol"]
    assert w.code == "unbound_symbol" and [t.get("name") for t in runtime] == ["greeting"]


@pytest.mark.parametrize("name", sorted(VALID))
def test_conformance_programs_load(name: str) -> None:
    load_program(VALID[name])


# ---- JSON text --------------------------------------------------------------------------------


def test_parse_json_text_ok() -> None:
    assert parse_json_text('{"@act": "`hi`"}') == {"@act": "`hi`"}


def test_parse_json_text_malformed_names_line_and_column() -> None:
    with pytest.raises(ValidationError) as info:
        parse_json_text('{\n  "@act": "`hi`",\n}', source="hello.json")
    (issue,) = info.value.issues
    assert (issue.pointer, issue.code) == ("", "malformed_json")
    assert "line 3, column 1" in issue.message and "hello.json" in issue.message


def test_parse_json_text_rejects_nan() -> None:
    with pytest.raises(ValidationError) as info:
        parse_json_text('{"@act": "NaN is fine here",\n "x": NaN}')
    assert "line 2, column 7" in info.value.issues[0].message


def test_parse_json_text_deep_nesting() -> None:
    with pytest.raises(ValidationError) as info:
        parse_json_text("[" * 200_000 + "]" * 200_000)
    assert "too deeply" in info.value.issues[0].message


def test_parse_json_text_duplicate_keys() -> None:
    with pytest.raises(ValidationError) as info:
        parse_json_text('{"@do": [{"@act": "`a`", "@act": "`b`"}]}')
    (issue,) = info.value.issues
    assert (issue.pointer, issue.code) == ("/@do/0", "duplicate_key") and "@act" in issue.message


def test_parse_json_text_rejects_non_text() -> None:
    with pytest.raises(ValidationError):
        parse_json_text(b"{}")  # type: ignore[arg-type]


# ---- never raises -------------------------------------------------------------------------------

JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False)
    | st.sampled_from(["", "x", "`x`", "@act", "input", "_input", "Hello there", "`"])
    | st.text(max_size=5),
    lambda kids: st.lists(kids, max_size=4)
    | st.dictionaries(
        st.sampled_from(["@act", "@set", "@def", "@run", "@use", "@pop", "@hop", "@do",
                         "@fork", "if", "await", "once", "val", "args", "import", "scheme",
                         "id", "note", "dmpl", "main", "components", "fluents", "utility",
                         "depth", "mcts", "greedy", "x", "`k`"]) | st.text(max_size=3),
        kids, max_size=4),
    max_leaves=30,
)


@settings(max_examples=300, deadline=None)
@given(JSON)
def test_validate_never_raises(value: Any) -> None:
    report = validate(value)
    out = report.to_json()
    assert out["valid"] == (not report.errors)
    json.dumps(out)
    for issue in report.errors + report.warnings:
        assert issue.pointer == "" or issue.pointer.startswith("/")


@settings(max_examples=100, deadline=None)
@given(JSON)
def test_validate_never_raises_inside_documents(value: Any) -> None:
    for program in (doc(value), doc({"@do": [value]}), doc({"@act": "`x`"}, components={"C": value}),
                    {"dmpl": "1.0", "utility": value, "main": {"@fork": [value]}}):
        validate(program)


def test_mapping_and_sequence_subclasses_are_json() -> None:
    from collections import OrderedDict

    program = OrderedDict([("await", True), ("@act", OrderedDict([("`k`", "`v`")]))])
    assert validate(program).to_json() == {"valid": True, "errors": [], "warnings": []}


def test_objects_with_hostile_equality_do_not_break_validation() -> None:
    class Weird:
        def __eq__(self, other: object) -> bool:
            raise RuntimeError("no comparing me")

        __hash__ = object.__hash__

    report = validate({"if": Weird(), "@act": [Weird()]})
    assert [e.code for e in report.errors] == ["not_json", "not_json"]


def test_warnings_come_in_document_order() -> None:
    stmts: list[Any] = [{"await": True, "@pop": 1}] + [{"@act": f"v{i}"} for i in range(12)]
    pointers = [w.pointer for w in warnings_of({"@do": stmts})]
    assert pointers == [f"/@do/{i}/@act" for i in range(1, 13)]


def test_case_variant_suggestions_hold_in_large_programs() -> None:
    sets = [{"@set": f"`Name-{i}`", "val": i} for i in range(6000)]
    reads = [{"@act": f"name_{i}"} for i in range(300)]
    ws = warnings_of({"@do": [{"await": True, "@pop": 1}, *sets, *reads]})
    assert len(ws) == 300
    assert [w.suggestion for w in ws] == [f"Name-{i}" for i in range(300)]


PYTHON_VALUES = st.recursive(
    st.none() | st.floats() | st.binary(max_size=3) | st.complex_numbers()
    | st.sampled_from(["`x`", "x", "@act", object(), Ellipsis, float("inf")]),
    lambda kids: st.lists(kids, max_size=3) | st.tuples(kids, kids)
    | st.frozensets(st.integers(), max_size=2)
    | st.dictionaries(st.one_of(st.sampled_from(["@act", "@do", "val", "main", "dmpl"]),
                                st.integers(), st.none()), kids, max_size=3),
    max_leaves=15,
)


@settings(max_examples=200, deadline=None)
@given(PYTHON_VALUES)
def test_validate_never_raises_on_python_values(value: Any) -> None:
    for program in (value, {"@act": value}, {"@do": [value]}, doc(value, fluents={"f": value})):
        report = validate(program)
        assert report.valid == (not report.errors)
