"""Semantics §10: what the W3C tools (DMS and its runtime) write and do, here."""

from __future__ import annotations

import json
from typing import Any

import pytest

from dmpl_core import ValidationError, load_program, validate
from dmpl_core.schema import SCHEMA_PATH
from dmpl_core.session import Session


def lit(s: str) -> str:
    return f"`{s}`"


def coin(scheme: Any) -> dict[str, Any]:
    return {"@do": [{"await": ["input"], "@fork": [{"@act": lit("heads")}, {"@act": lit("tails")}],
                     "scheme": scheme}]}


def flips(program: Any, seed: int, n: int = 8) -> list[Any]:
    s = Session(load_program(program), seed=seed)
    s.start()
    return [a for _ in range(n) for a in s.input(text="flip").acts]


@pytest.mark.parametrize("seed", range(6))
def test_depth_0_is_the_random_scheme_in_both_spellings(seed: int) -> None:
    want = flips(coin({"random": True}), seed)
    assert flips(coin({"`depth`": 0}), seed) == want
    assert flips(coin({"depth": 0}), seed) == want
    assert set(want) <= {"heads", "tails"}


def test_random_pick_over_many_seeds_uses_both_branches() -> None:
    seen = {tuple(flips(coin({"`depth`": 0}), seed, 3)) for seed in range(10)}
    assert len(seen) > 1


def updown(scheme: Any) -> dict[str, Any]:
    return {"@do": [{"once": True, "@set": lit("x"), "val": 5}, {"@fork": [
        {"@do": [{"@act": lit("up")}, {"@set": lit("x"), "val": ["+", "x", 1]}]},
        {"@do": [{"@act": lit("down")}, {"@set": lit("x"), "val": ["-", "x", 1]}]}],
        "scheme": scheme}]}


def run_acts(program: Any, max_acts: int = 4) -> list[Any]:
    from dmpl_core.limits import Limits

    return Session(load_program(program), seed=0, limits=Limits(max_acts=max_acts)).start().acts


def test_a_forks_model_replaces_the_documents_utility_for_its_lookahead() -> None:
    # The document prefers high x; the fork's own model prefers x = 0 and wins at that fork.
    doc = {"dmpl": "1.0", "utility": [{"fluent": "x", "points": [[0, 0], [10, 10]]}],
           "main": updown({"depth": 1, "model": [[{"x": 0}, {"x": 10}]], "idle": False})}
    assert run_acts(doc) == ["down"] * 4
    doc["main"] = updown({"depth": 1, "idle": False})
    assert run_acts(doc) == ["up"] * 4


def test_the_model_is_learned_once_per_distinct_model() -> None:
    program = load_program(updown({"`depth`": 1, "`model`": ["", ["", {"`x`": 0}, {"`x`": 10}]]}))
    fork = program.stmt_at("/@do/1")
    assert fork.model is not None and fork.model[0].fluent == "x"
    assert fork.idle is False  # an expression: the W3C runtime always runs a branch


def test_a_computed_model_is_evaluated_at_the_fork() -> None:
    doc = {"@do": [{"once": True, "@set": lit("pairs"), "val": ["", ["", {"`x`": 10}, {"`x`": 0}]]},
                   updown({"`depth`": 1, "`model`": "pairs"})]}
    assert run_acts(doc, 3) == ["up"] * 3


def test_plain_object_idles_where_expression_runs_the_best() -> None:
    nothing_better = {"@do": [{"once": True, "@set": lit("x"), "val": 0}, {"@fork": [
        {"@do": [{"@act": lit("worse")}, {"@set": lit("x"), "val": ["-", "x", 1]}]}],
        "scheme": {"depth": 1, "model": [[{"x": 0}, {"x": -5}]]}}]}
    assert run_acts(nothing_better) == []
    nothing_better["@do"][1]["scheme"] = {"`depth`": 1, "`model`": ["", ["", {"`x`": 0},
                                                                        {"`x`": -5}]]}
    assert run_acts(nothing_better, 2) == ["worse", "worse"]


def test_a_computed_scheme_that_is_not_a_scheme_is_a_type_error_at_the_fork() -> None:
    doc = {"@do": [{"@set": lit("how"), "val": lit("fast")},
                   {"@fork": [{"@act": lit("a")}], "scheme": "how"}]}
    turn = Session(load_program(doc)).start()
    errors = [e for e in turn.events if e["type"] == "error"]
    assert [(e["code"], e["pointer"]) for e in errors] == [("type_error", "/@do/1")]
    assert "scheme" in errors[0]["message"]


def test_scheme_errors_point_at_the_scheme() -> None:
    doc = {"dmpl": "1.0", "main": {"@do": [{"@fork": [{"@act": lit("a")}],
                                            "scheme": {"`depth`": 1, "`idle`": 3}}]}}
    report = validate(doc)
    assert [(e.pointer, e.code) for e in report.errors] == [("/main/@do/0/scheme", "bad_scheme")]
    with pytest.raises(ValidationError):
        load_program(doc)


def test_the_schema_accepts_the_w3c_spellings() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(SCHEMA_PATH.read_text())
    for scheme in ({"`depth`": 1, "`model`": ["", ["", {"`x`": 0}, {"`x`": 1}]]},
                   {"depth": 0}, {"depth": 2, "model": [[{"x": 0}, {"x": 1}]], "idle": False},
                   {"mcts": {"iterations": 3, "depth": 2}, "idle": True}, "my_scheme"):
        jsonschema.validate({"@fork": [{"@act": lit("a")}], "scheme": scheme}, schema)


def test_nlu_reads_intent_then_text_and_cannot_be_set() -> None:
    s = Session(load_program({"@do": [{"await": ["input"], "@act": "_nlu"}]}))
    s.start()
    assert s.input(text="Maybe later").acts == ["Maybe later"]
    assert s.input(text="x", intent="later").acts == ["later"]
    turn = Session(load_program({"@set": "`_nlu`", "val": 1})).start()  # read-only (§2.7)
    assert [(e["code"], e["pointer"]) for e in turn.events if e["type"] == "error"] == [
        ("name_error", "")]


@pytest.mark.parametrize(("x", "y", "want"), [(2, 10, 1024), (2, -2, 0.25), (9, 0.5, 3.0),
                                               (0, 0, 1), (-2, 3, -8), (1.5, 2, 2.25)])
def test_pow(x: Any, y: Any, want: Any) -> None:
    got = Session(load_program({"@act": ["pow", x, y], "once": True})).start().acts
    assert got == [want] and type(got[0]) is type(want)


@pytest.mark.parametrize(("args", "code"), [([2, 5000], "limit_error"), ([0, -1], "type_error"),
                                            ([-1, 0.5], "type_error"), (["2", 1], "type_error"),
                                            ([1e300, 2], "type_error")])
def test_pow_errors(args: list[Any], code: str) -> None:
    turn = Session(load_program({"@do": [{"once": True, "@act": ["pow", *args]}]})).start()
    assert [(e["code"], e["pointer"]) for e in turn.events if e["type"] == "error"] == [
        (code, "/@do/0")]


def test_import_underscore_imports_everything_and_other_names_still_fail() -> None:
    comp = {"@do": [{"@set": lit("a"), "val": 1}, {"@set": lit("b"), "val": 2}]}
    doc = {"dmpl": "1.0", "components": {"lib": comp}, "main": {"@do": [
        {"@use": lit("lib"), "import": ["", lit("_")]}, {"await": ["input"], "@act": ["+", "a", "b"]}]}}
    s = Session(load_program(doc))
    s.start()
    assert s.input(text="go").acts == [3]
    doc["main"]["@do"][0]["import"] = ["", lit("c")]
    turn = Session(load_program(doc)).start()
    assert [e["code"] for e in turn.events if e["type"] == "error"] == ["name_error"]


def wash_dishes_doc() -> dict[str, Any]:
    wash = {"@do": [{"@do": [{"@set": lit("n"), "val": 1}], "once": True},
                    {"@fork": [{"@do": [{"@act": lit("done")}, {"@pop": "n"}],
                                "if": [">=", "n", 2]}]},
                    {"await": ["input"], "@set": lit("n"), "val": ["+", "n", 1]}]}
    return {"dmpl": "1.0", "components": {"wash": wash}, "main": {"@do": [
        {"@run": lit("wash")}, {"@act": ["+", lit("washed "), ["to_str", "_return"]]}]}}


def test_once_in_a_component_is_per_run_and_survives_persistence() -> None:
    program = load_program(wash_dishes_doc())
    s = Session(program)
    assert s.start().acts == []  # inside the first run, waiting
    s = Session.from_state(program, json.loads(json.dumps(s.to_state())))
    assert s.input(text="x").acts == ["done", "washed 2"]  # a new pass of main: a second run
    s = Session.from_state(program, json.loads(json.dumps(s.to_state())))
    assert s.input(text="x").acts == ["done", "washed 2"]  # once ran again in that run


def test_once_in_main_stays_per_session() -> None:
    s = Session(load_program({"@do": [{"once": True, "@act": lit("hi")},
                                      {"await": ["input"], "@act": lit("ok")}]}))
    assert s.start().acts == ["hi"]
    assert s.input(text="a").acts == ["ok"]


def test_the_plan_trace_says_when_idle_false_ran_a_branch_that_improves_nothing() -> None:
    from dmpl_core.limits import Limits

    doc = {"@do": [{"once": True, "@set": lit("x"), "val": 0}, {"@fork": [
        {"@do": [{"@act": lit("worse")}, {"@set": lit("x"), "val": ["-", "x", 1]}]}],
        "scheme": {"depth": 1, "model": [[{"x": 0}, {"x": -5}]], "idle": False}}]}
    turn = Session(load_program(doc), limits=Limits(max_acts=1)).start()
    plan = next(t for t in turn.trace if t["type"] == "plan")
    assert plan["idle"] is False and plan["chosen"] == 0
    assert "runs its best one anyway (idle: false)" in plan["reason"]
