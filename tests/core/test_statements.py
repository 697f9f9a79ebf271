"""§3–§4 and §8: statements, passes, budgets, components, purity and runtime errors."""

from __future__ import annotations

import pytest

from dmpl_core import DmplError, SessionEnded
from tests.core._helpers import errors_of, session, talk

WAIT = {"await": ["input"], "@pop": None}


def test_if_false_skips_and_await_suspends() -> None:
    s, turns = talk({"@do": [{"if": False, "@act": "`no`"}, {"@act": "`yes`"}, WAIT]})
    assert turns == [["yes"]]
    assert s.status == "suspended"
    assert s.waiting_at == "/@do/2"


def test_set_dictionary_form_binds_by_key() -> None:
    s, _ = talk({"@do": [{"@set": {"`a`": "`x`", "`b`": "`y`"}, "val": {"`x`": 1, "`y`": 2}}, WAIT]})
    assert s.variables == {"a": 1, "b": 2}


@pytest.mark.parametrize(
    "stmt",
    [
        {"@set": ["", "`a`", "`b`"], "val": ["", 1]},
        {"@set": 5, "val": 1},
        {"@set": "`+`", "val": 1},
        {"@set": "`_input`", "val": 1},
        {"@def": "`f`", "val": {"@pop": 1}},
    ],
)
def test_bad_bindings_are_runtime_errors(stmt: dict) -> None:
    turn = session({"@do": [stmt, WAIT]}).start()
    code, pointer = errors_of(turn.events)[0]
    assert pointer == "/@do/0"
    assert code in ("type_error", "name_error")
    assert turn.status == "idle"


def test_pass_without_progress_is_idle_and_input_starts_a_new_pass() -> None:
    prog = {"@fork": [{"if": ["input", "`hi`"], "@act": "`hello`"}]}
    s, turns = talk(prog, "hi", "what")
    assert turns == [[], ["hello"], []]
    assert s.status == "idle"


def test_max_steps_budget_names_the_hottest_statement() -> None:
    prog = {"@do": [{"@set": "`n`", "val": 0}, {"@do": [{"@set": "`n`", "val": ["+", "n", 1]}, {"@hop": 1}]}]}
    s = session(prog, max_steps=500)
    turn = s.start()
    diag = [e for e in turn.events if e["type"] == "diagnostic"]
    assert diag and diag[0]["code"] == "budget_exhausted" and diag[0]["budget"] == "max_steps"
    assert diag[0]["pointer"] in ("/@do/1", "/@do/1/@do/0", "/@do/1/@do/1")
    assert turn.status == "idle"
    assert s.variables["n"] == 500 // 3  # three statements per round: @do, @set, @hop
    again = s.input(text="more")
    assert [e["code"] for e in again.events if e["type"] == "diagnostic"] == ["budget_exhausted"]


def test_time_budget() -> None:
    # Each round builds a 5000-element list: the allocation budget is lifted so that the clock
    # is what stops the turn (test_alloc_budget covers the allocation budget itself).
    prog = {"@do": [{"@set": "`n`", "val": ["+", 1, ["len", ["range", 0, 5000]]]}, {"@hop": 1}]}
    turn = session(prog, max_steps=10**9, max_ms=50, max_alloc=10**15).start()
    assert [e["budget"] for e in turn.events if e["type"] == "diagnostic"] == ["max_ms"]


def test_runaway_recursion_is_a_limit_error() -> None:
    prog = {"@do": [{"@def": ["", "`f`", "`n`"], "val": {"@pop": ["`f`", ["+", "n", 1]]}},
                    {"@act": ["`f`", 0]}, WAIT]}
    turn = session(prog).start()
    assert errors_of(turn.events)[0][0] == "limit_error"
    assert turn.status == "idle"


def test_cyclic_runs_hit_the_depth_limit() -> None:
    doc = {"dmpl": "1.0", "components": {"A": {"@run": "`B`"}, "B": {"@run": "`A`"}},
           "main": {"@run": "`A`"}}
    turn = session(doc).start()
    assert errors_of(turn.events)[0][0] == "limit_error"


def test_computed_component_name_that_does_not_exist() -> None:
    doc = {"dmpl": "1.0", "fluents": {"c": "Nope"}, "components": {"A": {"@pop": 1}},
           "main": {"@do": [{"@run": "c"}, WAIT]}}
    assert errors_of(session(doc).start().events) == [("component_error", "/main/@do/0")]


@pytest.mark.parametrize(
    ("body", "code"),
    [
        ({"@act": "`hi`"}, "purity_error"),
        ({"await": ["input"], "@pop": 1}, "purity_error"),
        ({"@hop": 1}, "type_error"),
    ],
)
def test_operator_bodies_are_pure(body: dict, code: str) -> None:
    prog = {"@do": [{"@def": ["", "`f`"], "val": body}, {"@act": ["`f`"]}, WAIT]}
    errs = errors_of(session(prog).start().events)
    assert errs[0] == (code, "/@do/0/val")


def test_operator_locals_do_not_leak() -> None:
    prog = {"@do": [
        {"@set": "`x`", "val": 1},
        {"@def": ["", "`f`", "`y`"], "val": {"@do": [{"@set": "`x`", "val": ["+", "x", "y"]}, {"@pop": "x"}]}},
        {"@act": ["", ["`f`", 10], ["`f`", 10], "x"]}, WAIT]}
    assert session(prog).start().acts == [[11, 11, 1]]


def test_use_sandbox_sees_an_empty_environment_and_imports_all() -> None:
    doc = {"dmpl": "1.0", "fluents": {"secret": 42},
           "components": {"Lib": {"@do": [{"@set": "`k`", "val": ["?", "`secret`"]},
                                          {"@def": ["", "`twice`", "`v`"], "val": {"@pop": ["*", 2, "v"]}}]}},
           "main": {"@do": [{"@use": "`Lib`"}, {"@act": ["", "k", ["twice", 4]]}, WAIT]}}
    assert session(doc).start().acts == [[False, 8]]


def test_use_sandbox_forbids_acts_and_reports_missing_imports() -> None:
    doc = {"dmpl": "1.0", "components": {"Loud": {"@act": "`x`"}, "Quiet": {"@set": "`a`", "val": 1}},
           "main": {"@fork": [{"if": ["input", "`a`"], "@use": "`Loud`"},
                              {"if": ["input", "`b`"], "@use": "`Quiet`", "import": "`zzz`"},
                              {"@do": [WAIT]}]}}
    s = session(doc)
    s.start()
    assert errors_of(s.input(text="a").events)[0][0] == "purity_error"
    assert errors_of(s.input(text="b").events) == [("name_error", "/main/@fork/1")]


def test_once_uses_the_statement_id() -> None:
    prog = {"@do": [{"id": "welcome", "once": True, "@act": "`welcome`"}, {"await": ["input"], "@set": "`x`", "val": 1}]}
    s, turns = talk(prog, "a")
    assert turns == [["welcome"], []]
    assert "welcome" in s.to_state()["once"]


def test_ended_session_rejects_input() -> None:
    s = session({"@pop": 7})
    turn = s.start()
    assert turn.status == "ended" and s.result == 7
    assert turn.events[-1] == {"type": "end", "result": 7}
    with pytest.raises(SessionEnded):
        s.input(text="hello")


def test_input_needs_text_or_intent() -> None:
    s = session({"@do": [WAIT]})
    with pytest.raises(DmplError):
        s.input(text="early")
    s.start()
    with pytest.raises(DmplError):
        s.input()


def test_unbound_symbols_read_null_and_warn_in_the_trace() -> None:
    turn = session({"@do": [{"@act": ["", "nothing_here"]}, WAIT]}).start()
    assert turn.acts == [[None]]
    assert [t["name"] for t in turn.trace if t["type"] == "warning"] == ["nothing_here"]


def test_act_budget_counts_per_input() -> None:
    prog = {"@do": [{"@act": "`a`"}, {"@act": "`b`"}, {"await": ["input"], "@act": "`c`"}]}
    s = session(prog, max_acts=2)
    assert s.start().acts == ["a", "b"]
    turn = s.input(text="go")
    assert turn.acts == ["c", "a"]
    assert [e["budget"] for e in turn.events if e["type"] == "diagnostic"] == ["max_acts"]
    assert [e["seq"] for e in turn.events if e["type"] == "act"] == [3, 4]


def test_errors_carry_the_statement_id_when_it_has_one() -> None:
    turn = session({"@do": [{"id": "divide", "@act": ["/", 1, 0]}, WAIT]}).start()
    err = next(e for e in turn.events if e["type"] == "error")
    assert (err["pointer"], err["id"], err["code"]) == ("/@do/0", "divide", "zero_division")


def test_use_sandbox_forks_are_greedy() -> None:
    doc = {"dmpl": "1.0", "components": {"Lib": {"scheme": {"random": True}, "@fork": [
        {"@set": "`v`", "val": 1}, {"@set": "`v`", "val": 2}]}},
           "main": {"@do": [{"@use": "`Lib`"}, {"@act": "v"}, WAIT]}}
    assert {session(doc, seed=k).start().acts[0] for k in range(12)} == {1}
