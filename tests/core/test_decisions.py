"""Real planning decisions remembered across sessions of one program change nothing a session
does: its acts, its trace and its state are those of deciding afresh."""

from __future__ import annotations

import gc
import json
from pathlib import Path
from typing import Any

import pytest

from dmpl_core import Limits, Session, _decisions, _frozen, load_program
from dmpl_core._decisions import MAX_DECISIONS, Decision, DecisionMemo, total_chars
from dmpl_core._metered import written_size
from dmpl_core.conformance import play_step
from dmpl_core.program import Program
from tests.core._helpers import acts_of

CASES = sorted(Path(__file__).with_name("conformance").glob("*.json"))
EXAMPLES = Path(__file__).parents[2] / "dmpl_core" / "examples"
DIALOGUES = {
    "cake_vendor.json": ["hi", "I'd like a cake", "no", "no", "sponge", "chocolate", "bye"],
    "planet_trivia.json": ["mars", "is it saturn?", "jupiter"],
}


def _conversation(program: Program, steps: list[dict[str, Any]], limits: Limits,
                  remember: bool) -> list[Any]:
    """Each step's events, trace and state, as a session of ``program`` sees them."""
    s = Session(program, seed=0, limits=limits)
    s.remember_decisions = remember
    seen = []
    for step in steps:
        turn = play_step(s, step)
        seen.append((turn.events, turn.trace, s.to_state()))
        if turn.status == "ended":
            break
    return json.loads(json.dumps(seen, default=str))


def _planning_cases() -> list[tuple[str, Any, list[dict[str, Any]], Limits]]:
    found = []
    for path in CASES:
        case = json.loads(path.read_text())
        if "steps" in case and "scheme" in json.dumps(case["program"]):
            found.append((path.stem, case["program"], case["steps"],
                          Limits.from_json(case.get("limits"))))
    for name, lines in DIALOGUES.items():
        steps = [{"start": True}, *({"input": {"text": t}} for t in lines)]
        found.append((name, json.loads((EXAMPLES / name).read_text()), steps, Limits()))
    return found


PLANNING = _planning_cases()


def test_there_are_planning_cases_to_compare() -> None:
    assert len(PLANNING) >= 8


@pytest.mark.parametrize(("document", "steps", "limits"), [p[1:] for p in PLANNING],
                         ids=[p[0] for p in PLANNING])
def test_a_remembered_decision_is_the_decision(document: Any, steps: list[dict[str, Any]],
                                                limits: Limits) -> None:
    fresh = _conversation(load_program(document), steps, limits, remember=False)
    program = load_program(document)
    first = _conversation(program, steps, limits, remember=True)
    again = _conversation(program, steps, limits, remember=True)  # (from the memo)
    assert first == fresh
    assert again == fresh


def test_the_cake_vendor_decides_each_situation_once() -> None:
    program = load_program(json.loads((EXAMPLES / "cake_vendor.json").read_text()))
    for _ in range(3):
        s = Session(program)
        s.start()
        for text in DIALOGUES["cake_vendor.json"]:
            if s.input(text=text).status == "ended":
                break
    assert 0 < len(program.decisions) <= 8
    # What is kept is counted with the keys (the order, the input), not the traces alone.
    assert program.decisions.chars > _trace_chars(program)


def _trace_chars(program: Program) -> int:
    traces = 0

    def count(n: int) -> None:
        nonlocal traces
        traces += n

    for known in program.decisions.decisions():
        written_size(known.trace, count)
    return traces


# A fork whose first branch builds 3 000 elements in its lookahead; ``big`` makes the turn
# build 6 000 elements first, in a pass before the fork, from which the fork stands in the
# same state as without it.
_METERED = {
    "dmpl": "1.0",
    "fluents": {"x": 0, "started": False, "done": False},
    "utility": [{"if": "done", "reward": 10}],
    "main": {"@do": [
        {"if": ["!", "started"], "await": ["input"], "@do": [
            {"@set": "`started`", "val": True},
            {"if": ["input", "`big`"], "@set": "`x`", "val": 1}]},
        {"if": ["==", "x", 1], "@do": [
            {"@act": ["len", ["range", 0, 6000]]}, {"@set": "`x`", "val": 0}]},
        {"if": ["&&", "started", ["!", ["input"]]], "scheme": {"depth": 2}, "@fork": [
            {"if": ["!", "done"], "@do": [
                {"@act": ["len", ["range", 0, 3000]]}, {"@set": "`done`", "val": True}]},
            {"if": ["!", "done"], "@do": [
                {"@act": "`cheap`"}, {"@set": "`done`", "val": True}]}]},
    ]},
}


def test_a_decision_is_not_taken_again_when_the_meter_has_no_room_for_its_lookahead() -> None:
    limits = Limits(max_alloc=8000)
    program = load_program(_METERED)

    def acts(text: str, remember: bool, prog: Program) -> list[Any]:
        s = Session(prog, limits=limits)
        s.remember_decisions = remember
        s.start()
        return acts_of(s.input(text=text).events)

    assert acts("small", True, program) == [3000]  # the first branch, now remembered
    assert len(program.decisions) == 1
    # its key counted as it was before the lookahead's own keys (nested decisions) ran
    assert program.decisions.chars > _trace_chars(program)
    # From a fuller meter the first branch's lookahead passes max_alloc: the cheap one wins,
    # as it does deciding afresh.
    assert acts("big", True, program) == [6000, "cheap"]
    assert acts("big", False, load_program(_METERED)) == [6000, "cheap"]
    assert acts("small", True, program) == [3000]


def test_a_random_program_is_never_remembered() -> None:
    doc = {"dmpl": "1.0", "fluents": {"done": False},
           "utility": [{"if": "done", "reward": 1}],
           "main": {"@do": [{"@act": ["pick", ["range", 0, 9]]}, {"if": ["!", "done"], "scheme": {"depth": 1},
                                                        "@fork": [{"@set": "`done`", "val": True}]}]}}
    program = load_program(doc)
    assert program.uses_random
    Session(program).start()
    assert len(program.decisions) == 0


def test_the_memo_is_bounded_in_count_and_size() -> None:
    memo = DecisionMemo()
    small = Decision(0, {"type": "plan"}, 0, 0, 0)
    for i in range(MAX_DECISIONS + 10):
        memo.add(i, small, 0)
    assert len(memo) == MAX_DECISIONS
    assert memo.get(0) is None and memo.get(MAX_DECISIONS + 9) is small  # the oldest went
    memo.add("huge state", small, 100_000)
    memo.add("huge trace", Decision(0, {"acts": ["x" * 100_000]}, 0, 0, 0), 0)
    assert memo.get("huge state") is None and memo.get("huge trace") is None


def test_the_memos_of_a_process_are_bounded_together(monkeypatch: pytest.MonkeyPatch) -> None:
    before = total_chars()
    monkeypatch.setattr(_decisions, "MAX_TOTAL_CHARS", before + 25_000)
    decision = Decision(0, {"reason": "x" * 10_000}, 0, 0, 0)
    a, b = DecisionMemo(), DecisionMemo()
    a.add("k", decision, 0)
    b.add("k", decision, 0)
    assert total_chars() > before + 20_000
    c = DecisionMemo()
    c.add("k", decision, 0)  # past the process's bound: not kept
    assert c.get("k") is None and b.get("k") is decision
    del a  # a program's memo goes with it, and so does what it held
    gc.collect()
    c.add("k", decision, 0)
    assert c.get("k") is decision


def test_a_table_the_policy_keeps_is_frozen_once_for_all_its_decisions(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # A 90 000-element table and a planning fork run until max_steps: keying each decision
    # froze the table again, outside every budget (the turn ran 9 s past a 5 s max_ms).
    doc = {"dmpl": "1.0", "fluents": {"n": 0, "t": None},
           "utility": [{"if": ["==", "n", -1], "reward": 1}],
           "main": {"@do": [
               {"if": ["==", "t", None], "@set": "`t`", "val": ["range", 0, 90_000]},
               {"scheme": {"depth": 1, "idle": False},
                "@fork": [{"@set": "`n`", "val": ["+", "n", 1]}]},
               {"@set": "`n`", "val": ["+", "n", 1]}]}}
    frozen_tables = []
    real_freeze = _frozen.freeze

    def counting(v: Any) -> Any:
        if type(v) is list and len(v) == 90_000:
            frozen_tables.append(v)
        return real_freeze(v)

    monkeypatch.setattr(_frozen, "freeze", counting)
    program = load_program(doc)
    s = Session(program)
    turn = s.start()
    assert [e["budget"] for e in turn.events if e.get("code") == "budget_exhausted"] == [
        "max_steps"]
    assert s.variables["n"] > 1000  # many decisions, each keyed
    assert len(frozen_tables) == 1
    assert len(program.decisions) == 0  # (a key that holds the table is too large to keep)


def test_a_state_holding_an_operator_is_never_remembered() -> None:
    doc = {"dmpl": "1.0", "fluents": {"done": False},
           "utility": [{"if": "done", "reward": 1}],
           "main": {"@do": [{"@def": ["", "`twice`", "`x`"], "val": {"@pop": ["*", 2, "x"]}},
                            {"if": ["!", "done"], "scheme": {"depth": 1},
                             "@fork": [{"@set": "`done`", "val": True}]}]}}
    program = load_program(doc)
    s = Session(program)
    s.start()
    assert s.variables["done"] is True  # (it decided)
    assert len(program.decisions) == 0


def test_a_decision_is_counted_with_its_key_though_its_lookahead_decides_again() -> None:
    doc = {"dmpl": "1.0", "fluents": {"n": 0, "note": "x" * 200},
           "utility": [{"if": [">=", "n", 2], "reward": 1}],
           "main": {"if": ["<", "n", 2], "scheme": {"depth": 3},
                    "@fork": [{"@set": "`n`", "val": ["+", "n", 1]}, {"@act": "`wait`"}]}}
    program = load_program(doc)
    Session(program).start()
    assert len(program.decisions) >= 1
    assert program.decisions.chars >= _trace_chars(program) + 200 * len(program.decisions)
