"""§6: utility, lookahead planning, tie-breaks, the plan trace and its explanations."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from dmpl_core import load_program
from tests.core._helpers import session

CASES = Path(__file__).with_name("conformance")


def case_program(name: str) -> Any:
    return json.loads((CASES / f"{name}.json").read_text())["program"]


def plan_of(turn: Any) -> dict[str, Any]:
    plans = [t for t in turn.trace if t["type"] == "plan"]
    assert plans, turn.trace
    return plans[0]


def test_fluent_potentials_interpolate_and_clamp() -> None:
    doc = {"dmpl": "1.0", "fluents": {"t": 0, "ok": False},
           "utility": [{"fluent": "t", "points": [[0, 0], [10, 5]]}, {"fluent": "ok", "points": [[0, 0], [1, 2]]}],
           "main": {"@do": [{"await": ["input"], "@set": "`t`", "val": ["to_num", ["get", "`text`", "_input"]]}]}}
    s = session(doc)
    s.start()
    for text, want in [("4", 2.0), ("-3", 0.0), ("99", 5.0)]:
        s.input(text=text)
        assert s.utility() == want
    s.vars["ok"] = True
    assert s.utility() == 7.0


def test_nothing_worth_doing_when_no_branch_gains() -> None:
    doc = {"dmpl": "1.0", "fluents": {"done": True}, "utility": [{"if": "done", "reward": 1}],
           "main": {"scheme": {"depth": 2}, "@fork": [{"@act": "`chatter`"}, {"@set": "`done`", "val": True}]}}
    turn = session(doc).start()
    assert turn.acts == [] and turn.status == "idle"
    plan = plan_of(turn)
    assert plan["chosen"] is None
    assert plan["reason"].startswith("Nothing worth doing")


def test_trace_reports_values_horizons_and_the_winner() -> None:
    turn = session(case_program("planning-fewest-passes-tiebreak")).start()
    plan = plan_of(turn)
    assert plan["horizon"] == 2
    assert [(b["index"], b["value"], b["passes"]) for b in plan["branches"]] == [(0, 1.0, 2), (1, 1.0, 1)]
    assert plan["chosen"] == 1
    assert "fewer passes" in plan["reason"]


def test_erroring_branch_is_minus_infinity_in_the_trace() -> None:
    turn = session(case_program("sim-error-is-minus-infinity")).start()
    plan = plan_of(turn)
    premium = plan["branches"][0]
    assert premium["value"] == "-inf" and premium["outcome"] == "error"
    assert "zero_division" in premium["error"]
    assert plan["chosen"] == 1
    assert "fails" in plan["reason"]


def test_explanation_names_the_gain_of_each_branch() -> None:
    turn = session(case_program("utility-cake-vendor")).start()
    plan = plan_of(turn)
    assert "gains +10 (+10 greeted)" in plan["reason"]
    assert "greeting" in plan["reason"]
    greet = plan["branches"][0]
    assert greet["gains"] == [{"rule": "greeted", "pointer": "/utility/0", "delta": 10.0}]


def test_simulation_budget_ends_paths_and_is_reported() -> None:
    doc = {"dmpl": "1.0", "fluents": {"n": 0}, "utility": [{"reward": "n"}],
           "main": {"scheme": {"depth": 4}, "@fork": [
               {"@do": [{"@set": "`n`", "val": ["+", "n", 1]}, {"@act": "n"}]},
               {"@do": [{"@set": "`n`", "val": ["+", "n", 2]}, {"@act": "n"}]},
               {"@do": [{"@set": "`n`", "val": ["+", "n", 3]}, {"@act": "n"}]},
           ]}}
    turn = session(doc, max_sim_steps=40, max_acts=3).start()
    plan = plan_of(turn)
    assert plan["budget_spent"] is True
    assert any(b["outcome"] == "budget" for b in plan["branches"])
    assert turn.acts  # a choice was still made with what was found


def test_planning_without_utility_prefers_input_handlers_then_order() -> None:
    prog = {"@do": [{"@act": "`ask`"}, {"await": ["input"], "scheme": {"depth": 2}, "@fork": [
        {"@act": "`generic`"}, {"if": ["input", "`hello`"], "@act": "`hi there`"}]}]}
    s = session(prog)
    s.start()
    assert s.input(text="hello").acts[0] == "hi there"
    assert s.input(text="other").acts[0] == "generic"


def test_transposition_table_changes_no_choice_on_lcm_and_gcd() -> None:
    for name, result in [("utility-lcm", 24), ("utility-gcd", 4)]:
        outcomes = []
        for merge in (True, False):
            # Without merging, lcm's search takes seconds: the time budget is not what this
            # checks, and a loaded machine would end it first (result null).
            s = session(case_program(name), max_ms=120_000)
            s.transpositions = merge
            turn = s.start()
            outcomes.append((s.result, [t["chosen"] for t in turn.trace if t["type"] == "plan"]))
        assert outcomes[0] == outcomes[1]
        assert outcomes[0][0] == result


def test_utility_of_a_loaded_program() -> None:
    program = load_program(case_program("utility-gcd"))
    assert program.has_utility and len(program.utility) == 3


def test_preferences_are_learned_into_utility_at_load() -> None:
    doc = {"dmpl": "1.0", "fluents": {"known_type": False, "known_flavor": False},
           "preferences": [
               {"prefer": {"known_type": True}, "over": {"known_type": False}},
               {"prefer": {"known_type": True, "known_flavor": True},
                "over": {"known_type": True, "known_flavor": False}}],
           "main": {"scheme": {"depth": 1}, "@fork": [
               {"@act": "`small talk`"},
               {"if": ["!", "known_type"], "@do": [{"@act": "`type?`"}, {"@set": "`known_type`", "val": True}]},
               {"if": ["&&", "known_type", ["!", "known_flavor"]],
                "@do": [{"@act": "`flavor?`"}, {"@set": "`known_flavor`", "val": True}]}]}}
    program = load_program(doc)
    assert program.has_utility
    assert {r["fluent"] for r in program.learned.rules} == {"known_type", "known_flavor"}
    assert session(doc).start().acts == ["type?", "flavor?"]


def test_rules_are_named_in_words_in_explanations() -> None:
    from dmpl_core.program import _rule_label

    assert _rule_label({"if": ["!=", "cavities", None], "reward": 10}) == "cavities is known"
    assert _rule_label({"if": ["&&", ["|", "a0", "c"], ["==", "b", 2]], "reward": 1}) == "a0 divides c and b = 2"
    assert _rule_label({"note": "the order is complete", "if": "done", "reward": 1}) == "the order is complete"
    assert _rule_label({"reward": 1}) == "always"
