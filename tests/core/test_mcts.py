"""§6.2 extensions: the mcts and random fork schemes."""

from __future__ import annotations

import copy
import json
import time
from pathlib import Path
from typing import Any

from tests.core._helpers import session

LCM = json.loads((Path(__file__).with_name("conformance") / "utility-lcm.json").read_text())["program"]


def with_scheme(doc: dict[str, Any], scheme: dict[str, Any]) -> dict[str, Any]:
    d = copy.deepcopy(doc)
    d["main"]["scheme"] = scheme
    return d


def wide(branches: int) -> dict[str, Any]:
    """Branch k adds k to a score; only the last one is worth the most, at every step."""
    return {"dmpl": "1.0", "fluents": {"score": 0, "steps": 0}, "utility": [{"reward": "score"}],
            "main": {"@fork": [
                {"if": ["<", "steps", 8], "@do": [
                    {"@set": "`score`", "val": ["+", "score", k]},
                    {"@set": "`steps`", "val": ["+", "steps", 1]}]}
                for k in range(branches)]}}


def test_mcts_finds_the_lcm_with_a_fixed_seed() -> None:
    doc = with_scheme(LCM, {"mcts": {"iterations": 2000, "depth": 6, "time_ms": 60000}})
    s = session(doc, seed=0)
    turn = s.start()
    assert s.result == 24
    plans = [t for t in turn.trace if t["type"] == "plan"]
    assert plans and all(len(p["branches"]) == 5 for p in plans)


def test_mcts_is_reproducible_from_the_seed() -> None:
    doc = with_scheme(LCM, {"mcts": {"iterations": 300, "depth": 6, "time_ms": 60000}})
    runs = []
    for _ in range(2):
        s = session(doc, seed=5)
        t = s.start()
        runs.append((s.result, [p["chosen"] for p in t.trace]))
    assert runs[0] == runs[1]


def first_decision(doc: dict[str, Any]) -> tuple[dict[str, Any], float]:
    s = session(doc, max_acts=100, max_ms=60000)
    started = time.perf_counter()
    turn = s.start(should_stop=lambda: s.variables.get("steps", 0) >= 1)
    assert turn.interrupted  # stopped right after the first real decision
    return next(t for t in turn.trace if t["type"] == "plan"), time.perf_counter() - started


def test_mcts_makes_the_sound_choice_where_exhaustive_lookahead_is_hopeless() -> None:
    doc = wide(12)  # 12 branches, 8 passes deep: 12**8 paths
    doc["main"]["scheme"] = {"mcts": {"iterations": 2000, "depth": 8, "time_ms": 600000}}
    plan, _ = first_decision(doc)
    assert plan["mcts"]["iterations"] == 2000
    assert plan["chosen"] == 11  # the branch that adds most, at every step


def test_mcts_is_anytime_within_its_time_budget() -> None:
    doc = wide(12)
    doc["main"]["scheme"] = {"mcts": {"iterations": 10**7, "depth": 8, "time_ms": 100}}
    plan, elapsed = first_decision(doc)
    assert 0 < plan["mcts"]["iterations"] < 10**7  # stopped by the clock, not the count
    assert plan["chosen"] is not None
    assert elapsed < 10  # the budget, with room for a loaded machine


def test_random_scheme_picks_among_eligible_branches_with_the_session_rng() -> None:
    prog = {"@do": [{"scheme": {"random": True}, "@fork": [
        {"if": False, "@act": "`never`"}, {"@act": "`a`"}, {"@act": "`b`"}, {"@act": "`c`"}]},
        {"await": ["input"], "@pop": None}]}
    seen = {tuple(session(prog, seed=k).start().acts) for k in range(40)}
    assert seen == {("a",), ("b",), ("c",)}
