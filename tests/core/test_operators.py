"""§2: values, operators, their exact types and errors."""

from __future__ import annotations

from typing import Any

import pytest

from tests.core._helpers import errors_of, session


def evaluate(expr: Any, **fluents: Any) -> Any:
    doc = {"dmpl": "1.0", "fluents": fluents,
           "main": {"@do": [{"@act": expr}, {"await": ["input"], "@pop": None}]}}
    turn = session(doc).start()
    assert not errors_of(turn.events), turn.events
    return turn.acts[0]


def error_code(expr: Any, **limits: Any) -> str:
    turn = session({"@do": [{"@act": expr}, {"await": ["input"], "@pop": None}]}, **limits).start()
    errs = errors_of(turn.events)
    assert errs, f"expected an error, got acts {turn.acts}"
    assert errs[0][1] == "/@do/0"
    return errs[0][0]


@pytest.mark.parametrize(
    ("expr", "want"),
    [
        (["/", 8, 2], 4.0),
        (["//", 7, 2], 3),
        (["//", -7, 2], -4),
        (["%", 7, -3], -2),
        (["+", 1, 2.5], 3.5),
        (["-", 5], -5),
        (["*", 2, 3, 4], 24),
        (["to_num", "`12`"], 12),
        (["to_num", "` 2.50 `"], 2.5),
        (["to_num", "`3.0`"], 3),
        (["floor", -1.5], -2),
        (["len", {"`a`": 1}], 1),
        (["len", "`héllo`"], 5),
        (["++", "`ab`", "`cd`"], "abcd"),
        (["range", 5, 0, -2], [5, 3, 1]),
        (["enumFromTo", 3, 1], []),
        (["map", "`+`", ["", 1, 2], ["", 10, 20, 30]], [11, 22]),
        (["sort", ["", "`b`", "`a`"]], ["a", "b"]),
        (["==", ["", 1, {"`a`": 2}], ["", 1.0, {"`a`": 2.0}]], True),
        (["==", True, 1], False),
        (["==", None, False], False),
        (["<", "`abc`", "`abd`"], True),
        (["&&", 1, "`x`", ["", 0]], True),
        (["||", 0, "``", [""], {}], False),
        (["!", {}], True),
        (["in", "`ell`", "`hello`"], True),
        (["in", "`k`", {"`k`": None}], True),
        (["in", ["", 1], ["", ["", 1.0]]], True),
        (["get", 5, ["", 1]], None),
        (["get", -1, ["", 1]], None),
        (["get", "`z`", {"`a`": 1}], None),
        (["patch", {"`a`": {"`b`": 1, "`c`": 2}}, {"`a`": {"`c`": None, "`d`": 3}}], {"a": {"b": 1, "d": 3}}),
        (["patch", {"`a`": 1}, "`replaced`"], "replaced"),
        (["edit", {"`a`": {"`b`": 1}}, 5, "`a`", "`b`"], {"a": {"b": 5}}),
        (["edit", ["", 1, 2], 9, 1], [1, 9]),
        (["edit", {}, 1, "`x`", "`y`"], {"x": {"y": 1}}),
        (["from_list", [""]], {}),
        (["|", 0, 5], False),
        (["|", 3, 0], True),
        (["to_str", ["", "`é`"]], '["é"]'),
        (["to_str", 1e20], "1e+20"),
        (["?", "`x`"], True),
        (["exists", "`nope`"], False),
    ],
)
def test_operator_results(expr: Any, want: Any) -> None:
    assert evaluate(expr, x=1) == want
    assert type(evaluate(expr, x=1)) is type(want)


def test_dictionary_symbol_keys_are_evaluated() -> None:
    assert evaluate({"k": 1, "`lit`": "k"}, k="key") == {"key": 1, "lit": "key"}


def test_backticks_allow_any_characters() -> None:
    assert evaluate("`a ` b`") == "a ` b"
    assert evaluate("``") == ""


@pytest.mark.parametrize(
    ("expr", "code"),
    [
        (["+", 1, "`a`"], "type_error"),
        (["+", True, 1], "type_error"),
        (["/", 1, 0], "zero_division"),
        (["%", 1, 0.0], "zero_division"),
        (["//", 1, 0], "zero_division"),
        (["to_num", "`abc`"], "type_error"),
        (["to_num", 4], "type_error"),
        (["len", 4], "type_error"),
        (["<", 1, "`a`"], "type_error"),
        (["sort", ["", 1, "`a`"]], "type_error"),
        (["get", "`a`", ["", 1]], "type_error"),
        (["get", 0, None], "type_error"),
        (["range", 0, 10, 0], "type_error"),
        (["range", 0, 1000000], "limit_error"),
        (["nosuchop", 1], "name_error"),
        ([1, 2], "type_error"),
        (["to_str", "+"], "type_error"),
        (["floor", "`1`"], "type_error"),
        (["len"], "type_error"),
        (["!", 1, 2], "type_error"),
        (["*", ["*", 99999999999999999999, 99999999999999999999], ["range", 0, 1]], "type_error"),
        (["/", 1e308, 1e-308], "limit_error"),
        (["in", 1, "`abc`"], "type_error"),
    ],
)
def test_operator_errors(expr: Any, code: str) -> None:
    assert error_code(expr) == code


def test_collection_limit_is_a_limit_error() -> None:
    assert error_code(["++", ["range", 0, 60], ["range", 0, 60]], max_collection=100) == "limit_error"
    assert error_code(["+", "`aaaaaaaaaa`", "`aaaaaaaaaa`"], max_collection=15) == "limit_error"


def test_huge_integers_are_a_limit_error() -> None:
    doc = {"dmpl": "1.0", "fluents": {"x": 2},
           "main": {"@do": [{"@set": "`x`", "val": ["*", "x", "x"]}, {"@hop": 1}]}}
    turn = session(doc).start()
    assert errors_of(turn.events)[0][0] == "limit_error"


def test_shuffle_and_pick_follow_the_seed() -> None:
    prog = {"@do": [{"@act": ["shuffle", ["range", 0, 20]]}, {"@act": ["pick", ["range", 0, 1000]]},
                    {"await": ["input"], "@pop": None}]}
    a = session(prog, seed=7).start().acts
    b = session(prog, seed=7).start().acts
    c = session(prog, seed=8).start().acts
    assert a == b
    assert a != c
    assert sorted(a[0]) == list(range(20))


def test_integral_float_indexes_are_indexes() -> None:
    assert evaluate(["get", 1.0, ["", "`a`", "`b`"]]) == "b"
    assert evaluate(["edit", ["", 1, 2], 7, 0.0]) == [7, 2]
    assert error_code(["get", 0.5, ["", 1]]) == "type_error"
