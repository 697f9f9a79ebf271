"""The state check counts the variables from what earlier checks measured, and the state is
written from the tables' earlier encodings (values are never changed in place): the verdict
is the one walk over the whole state would give, and the state the one encoding would."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import dmpl_core.session as session_module
from dmpl_core._metered import Allowance, Overflow, written_size
from dmpl_core.errors import DmplRuntimeError
from dmpl_core.program import load_program
from dmpl_core.session import Session
from dmpl_core.values import encode

_PROGRAM = load_program({"dmpl": "1.0", "main": {"await": ["input"], "@act": "`ok`"}})

_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.text(max_size=12),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=6), inner,
                                                                max_size=5),
    max_leaves=30,
)


def _one_walk(s: Session, limit: int) -> str | None:
    count = Allowance(limit)
    values = [s.vars, s.inp, s.ret_value, s.result, sorted(s.once)]
    values += [[f.saved, f.args] for f in s.frames]
    try:
        written_size(values, count, closures=True)
    except Overflow:
        return f"it would pass {limit} characters of JSON"
    except DmplRuntimeError as e:
        return f"it holds {e.message}"
    return None



def _size_of(s: Session) -> int:
    total = 0

    def add(n: int) -> None:
        nonlocal total
        total += n

    values = [s.vars, s.inp, s.ret_value, s.result, sorted(s.once)]
    values += [[f.saved, f.args] for f in s.frames]
    written_size(values, add, closures=True)
    return total


@settings(max_examples=150, deadline=None)
@given(turns=st.lists(st.dictionaries(st.sampled_from("abcde$"), _values, max_size=4),
                      min_size=1, max_size=4))
def test_the_state_written_is_the_whole_encoding(turns: list[dict[str, Any]]) -> None:
    s = Session(_PROGRAM)
    s.start()
    for changed in turns:  # a table kept from the last turn, replaced, or new
        s.vars.update(changed)
        assert s.state_problem(10**9) is None
        written = s.to_state()
        assert written["vars"] == encode(s.vars)
        assert Session.from_state(_PROGRAM, written).vars == s.vars


@settings(max_examples=150, deadline=None)
@given(turns=st.lists(st.dictionaries(st.sampled_from("abcde"), _values, max_size=4),
                      min_size=1, max_size=4),
       slack=st.integers(-3, 3))
def test_the_verdict_is_the_whole_walks(turns: list[dict[str, Any]], slack: int) -> None:
    s = Session(_PROGRAM)
    s.start()
    for changed in turns:  # each check after some variables changed, some kept
        s.vars.update(changed)
        size = _size_of(s)
        for limit in (size + slack, size, 10**9):
            if limit >= 0:
                assert s.state_problem(limit) == _one_walk(s, limit)


def test_a_shared_table_is_measured_once_and_a_deep_one_is_still_refused() -> None:
    s = Session(_PROGRAM)
    s.start()
    table = [{"name": f"item {i}", "price": i} for i in range(200)]
    s.vars["menu"] = table
    assert s.state_problem(10**6) is None
    assert s.state_problem(_size_of(s) - 1) == _one_walk(s, _size_of(s) - 1)
    deep: Any = 1
    for _ in range(120):
        deep = [deep]
    s.vars["deep"] = deep
    assert s.state_problem(10**9) == "it holds a value nested more than 100 levels deep"
    # A value shared so often that writing it out would be huge is refused without expanding.
    del s.vars["deep"]
    doubling: Any = "x" * 10
    for _ in range(60):
        doubling = [doubling, doubling]
    s.vars["huge"] = doubling
    assert s.state_problem(10**6) == "it would pass 1000000 characters of JSON"


def test_a_fluents_initial_table_is_written_from_one_encoding_for_the_program() -> None:
    menu = {"$special": ["soup", {"$price": 4}], "plain": [1, 2.5, None, True]}
    program = load_program({"dmpl": "1.0", "fluents": {"menu": menu, "n": 0},
                            "main": {"await": ["input"], "@set": "`n`", "val": ["+", "n", 1]}})
    first, second = Session(program), Session(program)
    for s in (first, second):
        s.start()
        s.input(text="hi")
        assert s.state_problem(10**6) is None
    written = [s.to_state()["vars"] for s in (first, second)]
    assert written[0] == written[1] == encode({"menu": menu, "n": 1})
    assert written[0]["menu"] is written[1]["menu"]  # one encoding, not one a session
    assert Session.from_state(program, second.to_state()).vars["menu"] == menu


def test_a_fluents_initial_table_is_measured_once_for_the_program(
        monkeypatch: pytest.MonkeyPatch) -> None:
    menu = [{"name": f"item {i}", "price": i} for i in range(200)]
    program = load_program({"dmpl": "1.0", "fluents": {"menu": menu, "n": 0},
                            "main": {"await": ["input"], "@set": "`n`", "val": ["+", "n", 1]}})
    walked: list[object] = []
    real = session_module.written_size

    def watched(value: Any, *args: Any, **kwargs: Any) -> bool:
        walked.append(value)
        return real(value, *args, **kwargs)

    monkeypatch.setattr(session_module, "written_size", watched)
    for _ in range(3):  # each a new session of the program, as a server starts them
        s = Session(program)
        s.start()
        size = _size_of(s)
        assert s.state_problem(size) is None
        assert s.state_problem(size - 1) == _one_walk(s, size - 1) is not None
    assert not any(v is program.fluents["menu"] for v in walked)  # the program measured it
