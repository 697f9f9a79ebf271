"""§2.8, §4.3: what operators build is paid for against ``max_alloc``; what they scan is stopped by
``max_ms`` inside the operator, so no program outlives its turn's budgets (issue 12 item 1)."""

from __future__ import annotations

from typing import Any

from dmpl_core import Limits
from tests.core._helpers import errors_of, session


def _doc(*stmts: Any) -> dict[str, Any]:
    return {"dmpl": "1.0", "main": {"@do": [*stmts, {"await": ["input"], "@pop": None}]}}


def _hostile(n: int) -> dict[str, Any]:
    """The issue's 300-byte draft: every prefix of range 0 n, as lists (n² / 2 elements)."""
    return _doc(
        {"@set": "`r`", "val": ["range", 0, n]},
        {"@set": "`big`", "val": ["len", ["map", "enumFromTo", ["map", "-", "r", "r"], "r"]]},
    )


def test_the_hostile_draft_ends_with_a_limit_error_at_the_operator() -> None:
    s = session(_hostile(3000), max_alloc=100_000)
    turn = s.start()
    errors = [e for e in turn.events if e["type"] == "error"]
    assert [(e["code"], e["pointer"], e["at"]) for e in errors] == [
        ("limit_error", "/main/@do/1", "/main/@do/1/val/1")
    ]
    assert "max_alloc" in errors[0]["message"]
    assert s.alloc <= 100_000 + 3001  # stopped at the call that crossed the line
    assert s.variables.get("big") is None
    # the session is idle and usable, and the next turn has its whole budget again
    assert turn.status == "idle"
    again = s.input(text="hi")
    assert errors_of(again.events) == [("limit_error", "/main/@do/1")]


def test_the_default_budget_stops_the_full_size_draft() -> None:
    turn = session(_hostile(3000)).start()  # 4.5 million elements
    assert errors_of(turn.events) == [("limit_error", "/main/@do/1")]


def test_a_budget_large_enough_lets_the_same_program_finish() -> None:
    turn = session(_hostile(300), max_alloc=100_000).start()
    assert errors_of(turn.events) == []


def test_an_act_pays_for_its_payload_written_out() -> None:
    # one list of 5 000 shared 100 times: 500 000 elements once written into the event
    doc = _doc({"@set": "`r`", "val": ["range", 0, 5000]}, {"@act": ["", *["r"] * 100]})
    turn = session(doc, max_alloc=200_000).start()
    assert errors_of(turn.events) == [("limit_error", "/main/@do/1")]
    assert not turn.acts


def test_to_str_refuses_a_text_longer_than_max_collection_before_writing_it() -> None:
    doc = _doc({"@set": "`r`", "val": ["range", 0, 5000]}, {"@act": ["to_str", ["", *["r"] * 100]]})
    turn = session(doc).start()
    errors = [e for e in turn.events if e["type"] == "error"]
    assert [(e["code"], e["at"]) for e in errors] == [("limit_error", "/main/@do/1/@act")]
    assert "to_str" in errors[0]["message"]


def test_comparing_shared_lists_is_stopped_by_the_deadline_inside_the_operator() -> None:
    # two equal 100 000-element lists, each shared 100 times: 10 million comparisons, no allocation
    doc = _doc(
        {"@set": "`a`", "val": ["range", 0, 100_000]},
        {"@set": "`b`", "val": ["range", 0, 100_000]},
        {"@set": "`same`", "val": ["==", ["", *["a"] * 100], ["", *["b"] * 100]]},
    )
    s = session(doc, max_ms=20)
    turn = s.start()
    budgets = [e for e in turn.events if e.get("code") == "budget_exhausted"]
    assert [e["budget"] for e in budgets] == ["max_ms"]
    assert "same" not in s.variables


def test_folding_over_shared_lists_is_stopped_by_the_deadline() -> None:
    doc = _doc(
        {"@set": "`a`", "val": ["range", 0, 100_000]},
        {"@set": "`sums`", "val": ["map", "foldl", ["", *["`+`"] * 100], ["", *[0] * 100],
                                  ["", *["a"] * 100]]},
    )
    turn = session(doc, max_ms=20).start()
    assert [e.get("budget") for e in turn.events if e["type"] == "diagnostic"] == ["max_ms"]


def test_every_runtime_error_names_the_failing_call() -> None:
    doc = _doc({"@act": {"`n`": ["+", 1, ["len", 5]]}})
    turn = session(doc).start()
    error = next(e for e in turn.events if e["type"] == "error")
    assert (error["code"], error["pointer"], error["at"]) == ("type_error", "/main/@do/0", "/main/@do/0/@act/`n`/2")


def test_max_alloc_is_a_limit_like_the_others() -> None:
    assert Limits.from_json({"max_alloc": 10}).max_alloc == 10
    assert Limits().to_json()["max_alloc"] == 2_000_000


_WRAP = {"@def": ["", "`wrap`", "`v`", "`k`"], "val": {"@do": [
    {"if": ["<=", "k", 0], "@pop": "v"}, {"@pop": ["wrap", ["", "v"], ["-", "k", 1]]}]}}


def test_a_value_nested_past_100_levels_is_not_written_out() -> None:
    # 150 levels of lists: buildable, but no act, to_str or stored state may carry it
    doc = _doc(_WRAP, {"@set": "`x`", "val": ["wrap", "`a`", 150]}, {"@act": "x"},
               {"@act": ["to_str", "x"]})
    s = session(doc)
    turn = s.start()
    errors = [e for e in turn.events if e["type"] == "error"]
    assert [(e["code"], e["pointer"]) for e in errors] == [("limit_error", "/main/@do/2")]
    assert "100 levels" in errors[0]["message"]
    assert s.state_problem(10**9) == "it holds a value nested more than 100 levels deep"
    shallow = session(_doc(_WRAP, {"@set": "`x`", "val": ["wrap", "`a`", 90]}, {"@act": ["to_str", "x"]}))
    assert errors_of(shallow.start().events) == [] and shallow.state_problem(10**9) is None
    assert shallow.state_problem(50) == "it would pass 50 characters of JSON"
