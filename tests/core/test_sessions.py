"""§5 and §9: input, barge-in, slicing, persistence and determinism."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from dmpl_core import DmplError, Session, load_program
from tests.core._helpers import session

QUIZ = {
    "dmpl": "1.0",
    "fluents": {"score": 0},
    "intents": {"yes": ["yes", "yeah", "sure"], "no": ["no", "nope"]},
    "components": {
        "Ask": {"@do": [{"@act": ["get", 0, "_args"]},
                        {"await": ["input"], "@pop": ["input", ["get", 1, "_args"]]}]},
    },
    "main": {"@fork": [
        {"if": ["input", "`stop`"], "@pop": "score"},
        {"@do": [
            {"@act": "`Ready?`"},
            {"await": ["input", "`yes`"], "@run": "`Ask`", "args": ["", "`2+2?`", "`4`"]},
            {"if": "_return", "@set": "`score`", "val": ["+", "score", 1]},
            {"@def": ["", "`cheer`", "`n`"], "val": {"@pop": ["+", "`Score: `", ["to_str", "n"]]}},
            {"@act": ["cheer", "score"]},
        ]},
    ]},
}


def replay(s: Session, inputs: list[str]) -> list[list[dict[str, Any]]]:
    return [s.input(text=t).events for t in inputs]


def test_nlu_fills_the_intent_from_examples() -> None:
    s = session(QUIZ)
    s.start()
    s.input(text="yeah!")
    assert s.frames[-1].component == "Ask"
    s.input(text="4")
    assert s.variables["score"] == 1


def test_state_is_plain_json_and_restores_exactly_at_every_step() -> None:
    inputs = ["sure", "4", "yes", "5", "hmm", "yes", "stop"]
    program = load_program(QUIZ)
    reference = Session(program, seed=3)
    reference.start()
    expected = replay(reference, inputs)
    for cut in range(len(inputs)):
        s = Session(program, seed=3)
        s.start()
        replay(s, inputs[:cut])
        state = json.loads(json.dumps(s.to_state()))
        restored = Session.from_state(load_program(QUIZ), state)
        assert replay(restored, inputs[cut:]) == expected[cut:]


def test_closures_survive_persistence() -> None:
    program = load_program(QUIZ)
    s = Session(program)
    s.start()
    s.input(text="yes")
    s.input(text="4")
    state = s.to_state()
    assert "$closure" in json.dumps(state)
    restored = Session.from_state(program, json.loads(json.dumps(state)))
    assert restored.variables["cheer"]["operator"] == "cheer"
    assert restored.input(text="yes").acts == ["2+2?"]


def test_dollar_keys_in_program_data_round_trip() -> None:
    prog = {"@do": [{"@set": "`d`", "val": {"`$op`": "`+`"}}, {"await": ["input"], "@act": "d"}]}
    program = load_program(prog)
    s = Session(program)
    s.start()
    restored = Session.from_state(program, json.loads(json.dumps(s.to_state())))
    assert restored.input(text="x").acts == [{"$op": "+"}]


def test_operators_nested_in_data_round_trip() -> None:
    # An operator inside a list inside a "$"-keyed dictionary inside a list: every level
    # of the state's encoding (scalars are skipped inline, containers recurse).
    prog = {"@do": [
        {"@set": "`d`", "val": ["", 1, {"`$k`": ["", "`x`", "+", None], "`n`": 2.5}]},
        {"await": ["input"], "@do": [
            {"@set": "`f`", "val": ["get", 1, ["get", "`$k`", ["get", 1, "d"]]]},
            {"@act": ["f", 3, 4]},
        ]},
    ]}
    program = load_program(prog)
    s = Session(program)
    s.start()
    state = json.loads(json.dumps(s.to_state()))
    assert state["vars"]["d"] == [1, {"$dict": {"$k": ["x", {"$op": "+"}, None], "n": 2.5}}]
    restored = Session.from_state(program, state)
    assert restored.variables["d"] == s.variables["d"]
    assert restored.input(text="go").acts == [7]


def test_a_bad_state_is_a_clear_error() -> None:
    program = load_program(QUIZ)
    with pytest.raises(DmplError):
        Session.from_state(program, {"format": "something else"})
    state = Session(program).to_state()
    state["frames"] = [{"component": "Missing"}]
    with pytest.raises(DmplError):
        Session.from_state(program, state)


def test_should_stop_interrupts_at_a_statement_boundary_and_resume_finishes() -> None:
    prog = {"@do": [{"@act": "`one`"}, {"@act": "`two`"}, {"@act": "`three`"}, {"await": ["input"], "@pop": None}]}
    s = session(prog)
    calls = {"n": 0}

    def stop_after_two() -> bool:
        calls["n"] += 1
        return calls["n"] > 3

    turn = s.start(should_stop=stop_after_two)
    assert turn.interrupted and turn.acts == ["one", "two"]
    assert s.resume().acts == ["three"]
    assert s.status == "suspended"


def test_barge_in_cancels_undelivered_acts_and_replans_from_the_current_position() -> None:
    prog = {"@fork": [
        {"if": ["input", "`stop`"], "@act": "`stopping`"},
        {"@do": [{"@act": "`a long story, part 1`"}, {"@act": "`part 2`"}, {"@act": "`part 3`"},
                 {"await": ["input"], "@act": "`the end`"}]},
    ]}
    s = session(prog)
    flag = {"stop": False}

    def stopper() -> bool:
        return flag["stop"]

    def deliver_then_interrupt() -> bool:
        if s.act_seq >= 1:
            flag["stop"] = True
        return stopper()

    turn = s.start(should_stop=deliver_then_interrupt)
    assert turn.interrupted and turn.acts == ["a long story, part 1"]
    state = json.loads(json.dumps(s.to_state()))  # the interrupted turn persists too
    s = Session.from_state(load_program(prog), state)
    turn = s.input(text="stop", cancelled=[1])
    assert turn.events[0] == {"type": "cancelled", "seqs": [1]}
    assert turn.acts == ["stopping", "a long story, part 1", "part 2", "part 3"]
    assert s.status == "suspended"


def test_barge_in_without_a_switch_continues_with_the_input_visible() -> None:
    prog = {"@do": [{"@act": "`q1`"}, {"@act": "`q2`"}, {"await": ["input"], "@act": ["get", "`text`", "_input"]},
                    {"await": ["input"], "@pop": None}]}
    s = session(prog)
    turn = s.start(should_stop=lambda: s.act_seq >= 1)
    assert turn.acts == ["q1"]
    turn = s.input(text="early answer", cancelled=[])
    assert turn.acts == ["q2", "early answer"]


def test_interrupting_a_planning_fork_restarts_the_decision() -> None:
    lcm = json.loads((Path(__file__).parent / "conformance" / "utility-lcm.json").read_text())["program"]
    s = session(lcm)
    polls = {"n": 0}

    def stop_inside_planning() -> bool:
        polls["n"] += 1
        return polls["n"] == 2  # the first poll inside the simulation of the root fork

    turn = s.start(should_stop=stop_inside_planning)
    assert turn.interrupted and turn.acts == []
    assert s.path == ["/main"] and s.frames[0].stack == []  # standing before the fork again
    assert s.resume().status == "ended"
    assert s.result == 24


def test_same_seed_same_session() -> None:
    prog = {"@do": [{"@act": ["pick", ["", "`a`", "`b`", "`c`", "`d`"]]},
                    {"scheme": {"random": True}, "@fork": [{"@act": 1}, {"@act": 2}, {"@act": 3}]},
                    {"await": ["input"], "@act": ["shuffle", ["range", 0, 5]]}]}
    runs = []
    for _ in range(2):
        s = session(prog, seed=11)
        runs.append([s.start().acts] + [s.input(text=str(i)).acts for i in range(5)])
    assert runs[0] == runs[1]


def test_a_fork_chooser_can_override_every_real_choice() -> None:
    prog = {"@do": [{"@act": "`q`"}, {"await": ["input"], "@fork": [
        {"if": ["input", "`a`"], "@act": "`A`"}, {"@act": "`B`"}, {"@act": "`C`"}]}]}
    asked: list[tuple[str, list[int], int | None]] = []

    def chooser(pointer: str, options: list[int], chosen: int | None) -> int | None:
        asked.append((pointer, options, chosen))
        return options[-1]

    s = Session(load_program(prog), fork_chooser=chooser)
    s.start()
    assert s.input(text="a").acts == ["C", "q"]
    assert asked == [("/@do/1", [0, 1, 2], 0)]
    bad = Session(load_program(prog), fork_chooser=lambda p, o, c: 7)
    bad.start()
    assert bad.input(text="x").events[0]["code"] == "type_error"


def test_the_fork_chooser_also_decides_switches_at_replanning() -> None:
    prog = {"@fork": [{"if": ["input", "`quit`"], "@act": "`bye`"},
                      {"@do": [{"@act": "`color?`"}, {"await": ["input"], "@act": "`noted`"}]}]}
    veto = Session(load_program(prog), fork_chooser=lambda p, options, chosen: 1 if p == "" else chosen)
    veto.start()
    assert veto.input(text="quit").acts == ["noted", "color?"]  # the switch to the handler was vetoed
    calls: list[tuple[list[int], int | None]] = []

    def watch(pointer: str, options: list[int], chosen: int | None) -> int | None:
        calls.append((options, chosen))
        return chosen

    s = Session(load_program(prog), fork_chooser=watch)
    s.start()
    assert s.input(text="quit").acts == ["bye", "color?"]
    assert ([0, 1], 0) in calls
