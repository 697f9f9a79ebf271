"""Property tests over random programs and inputs (hypothesis)."""

from __future__ import annotations

import contextlib
import json
from typing import Any

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dmpl_core import DmplError, Limits, Session, SessionEnded, load_program, validate

LIMITS = Limits(max_steps=400, max_acts=8, max_ms=60_000, max_sim_steps=3_000)

symbols = st.sampled_from(["x", "y"])
leaf_exprs = st.one_of(st.integers(-2, 3), symbols, st.just(["input"]), st.just(["input", "`a`"]),
                       st.just(["return"]), st.just(["get", "`text`", "_input"]), st.just("_return"))
exprs = st.recursive(
    leaf_exprs,
    lambda inner: st.tuples(st.sampled_from(["+", "-", "==", "<", "%", "//", "&&", "!"]), inner, inner).map(
        lambda t: [t[0], t[1]] if t[0] == "!" else list(t)
    ),
    max_leaves=4,
)
leaves = st.one_of(
    exprs.map(lambda e: {"@act": e}),
    st.tuples(symbols, exprs).map(lambda t: {"@set": f"`{t[0]}`", "val": t[1]}),
    st.integers(1, 3).map(lambda n: {"@hop": n}),
    exprs.map(lambda e: {"@pop": e}),
    st.just({"@run": "`A`"}),
    st.just({"@use": "`Lib`"}),
    st.just({"@act": ["twice", "x"]}),
)
schemes = st.sampled_from([None, {"depth": 1}, {"depth": 2}, {"random": True}])


def _compound(children: st.SearchStrategy[list[dict[str, Any]]]) -> st.SearchStrategy[dict[str, Any]]:
    do = children.map(lambda cs: {"@do": cs})
    fork = st.tuples(children, schemes).map(
        lambda t: {"@fork": t[0], **({"scheme": t[1]} if t[1] else {})}
    )
    return st.one_of(do, fork)


def _flags(stmt: st.SearchStrategy[dict[str, Any]]) -> st.SearchStrategy[dict[str, Any]]:
    return st.tuples(stmt, st.none() | exprs, st.sampled_from([None, ["input"], ["input", "`b`"], True]),
                     st.booleans()).map(
        lambda t: {**t[0], **({"if": t[1]} if t[1] is not None else {}),
                   **({"await": t[2]} if t[2] is not None else {}), **({"once": True} if t[3] else {})}
    )


statements = st.recursive(_flags(leaves), lambda inner: _flags(_compound(st.lists(inner, min_size=1, max_size=3))),
                          max_leaves=8)


@st.composite
def documents(draw: st.DrawFn) -> dict[str, Any]:
    doc: dict[str, Any] = {
        "dmpl": "1.0",
        "fluents": {"x": draw(st.integers(0, 2)), "y": 0},
        "components": {
            "A": draw(statements),
            "Lib": {"@def": ["", "`twice`", "`v`"], "val": {"@pop": ["*", 2, "v"]}},
        },
        "main": {"@do": [{"@use": "`Lib`"}, draw(statements)]},
    }
    if draw(st.booleans()):
        doc["utility"] = [{"reward": "x"}, {"if": ["==", "y", 1], "reward": 2}]
    return doc


inputs = st.lists(st.sampled_from(["a", "b", "c"]), max_size=5)


def run(doc: dict[str, Any], texts: list[str], seed: int = 0, merge: bool = True) -> list[Any]:
    """Every turn's events and status; the package's own errors are part of the record."""
    s = Session(load_program(doc), seed=seed, limits=LIMITS)
    s.transpositions = merge
    record: list[Any] = [_turn(s, None)]
    for t in texts:
        record.append(_turn(s, t))
    return record


def _turn(s: Session, text: str | None) -> Any:
    try:
        turn = s.start() if text is None else s.input(text=text)
    except SessionEnded:
        return "ended"
    assert len(turn.acts) <= LIMITS.max_acts
    assert s.steps <= LIMITS.max_steps
    return (turn.events, turn.status)


def valid(doc: dict[str, Any]) -> bool:
    return validate(doc).valid


COMMON = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@COMMON
@given(documents(), inputs)
def test_random_programs_only_raise_our_errors_and_respect_budgets(doc: dict[str, Any], texts: list[str]) -> None:
    assume(valid(doc))
    with contextlib.suppress(DmplError):  # our own error types are allowed; nothing else is
        run(doc, texts)


@COMMON
@given(documents(), inputs, st.integers(0, 5), st.integers(0, 2**32))
def test_persisting_after_any_step_gives_the_same_future(
    doc: dict[str, Any], texts: list[str], cut: int, seed: int
) -> None:
    assume(valid(doc))
    expected = run(doc, texts, seed)
    cut = min(cut, len(texts))
    program = load_program(doc)
    s = Session(program, seed=seed, limits=LIMITS)
    got = [_turn(s, None)]
    for t in texts[:cut]:
        got.append(_turn(s, t))
    state = json.loads(json.dumps(s.to_state()))
    s = Session.from_state(load_program(doc), state, limits=LIMITS)
    for t in texts[cut:]:
        got.append(_turn(s, t))
    assert got == expected


@COMMON
@given(documents(), inputs, st.integers(0, 2**32))
def test_same_seed_same_session(doc: dict[str, Any], texts: list[str], seed: int) -> None:
    assume(valid(doc))
    assert run(doc, texts, seed) == run(doc, texts, seed)


@COMMON
@given(documents(), inputs)
def test_merging_identical_situations_changes_no_choice(doc: dict[str, Any], texts: list[str]) -> None:
    assume(valid(doc))
    assert run(doc, texts, merge=True) == run(doc, texts, merge=False)
