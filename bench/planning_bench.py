"""Planning numbers (issue 3): lookahead per decision, LCM, MCTS, the transposition table."""

from __future__ import annotations

import copy
import json
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _util import fmt_ms, median_cpu_seconds, median_seconds

from dmpl_core import Limits, Session, load_program

CASES = Path(__file__).resolve().parent.parent / "tests" / "core" / "conformance"


def case(name: str) -> Any:
    return json.loads((CASES / f"{name}.json").read_text())["program"]


def per_decision(doc: Any, inputs: list[str], remember: bool = False) -> float:
    """Median time of one real planning decision over a replayed conversation: its lookahead,
    or with ``remember`` the decision as a later session of the program takes it again."""
    program = load_program(doc)
    times = []
    for _ in range(30):
        s = Session(program)
        s.remember_decisions = remember
        for text in [None, *inputs]:
            t0 = time.perf_counter()
            turn = s.start() if text is None else s.input(text=text)
            dt = time.perf_counter() - t0
            decisions = sum(1 for t in turn.trace if t["type"] == "plan")
            if decisions:
                times.append(dt / decisions)
    times.sort()
    return times[len(times) // 2]


def main() -> None:
    cake = case("utility-cake-vendor")
    cake3 = copy.deepcopy(cake)
    cake3["main"]["scheme"] = {"depth": 3}
    print(f"cake vendor, lookahead depth 3: {fmt_ms(per_decision(cake3, ['sponge', 'chocolate']))} per decision"
          " (target < 5 ms)")
    print(f"  the same decisions remembered, in later sessions: "
          f"{fmt_ms(per_decision(cake3, ['sponge', 'chocolate'], remember=True))} per decision")

    lcm = load_program(case("utility-lcm"))

    def solve(merge: bool) -> None:
        s = Session(lcm)
        s.transpositions = merge
        s.remember_decisions = False  # (the lookahead, not a decision taken again)
        s.start()
        assert s.result == 24

    merged = median_seconds(lambda: solve(True), repeat=5, warmup=1)
    plain = median_seconds(lambda: solve(False), repeat=3, warmup=0)
    print(f"LCM, depth-6 lookahead: {fmt_ms(merged)} (target < 500 ms); plain lookahead {fmt_ms(plain)}; "
          f"transposition table speedup x{plain / merged:.1f}")

    wide = {"dmpl": "1.0", "fluents": {"score": 0, "steps": 0}, "utility": [{"reward": "score"}],
            "main": {"scheme": {"mcts": {"iterations": 1000, "depth": 8, "time_ms": 60000}},
                     "@fork": [{"if": ["<", "steps", 8], "@do": [
                         {"@set": "`score`", "val": ["+", "score", ["*", k, ["+", 1, ["%", "steps", 3]]]]},
                         {"@set": "`steps`", "val": ["+", "steps", 1]}]} for k in range(10)]}}
    program = load_program(wide)

    stats: list[Any] = []

    def one_decision() -> None:
        s = Session(program, limits=Limits(max_steps=10**6))
        turn = s.start(should_stop=lambda: s.variables.get("score", 0) > 0)
        stats.append(next(t for t in turn.trace if t["type"] == "plan")["mcts"])

    secs = median_seconds(one_decision, repeat=5)
    cpu = median_cpu_seconds(one_decision, repeat=5)
    print(f"MCTS on a 10-branch, depth-8 program: {fmt_ms(secs)} per decision, {fmt_ms(cpu)} CPU (target < 200 ms "
          f"for 1000 iterations); ran {stats[-1]['iterations']} iterations, {stats[-1]['nodes']} nodes, "
          f"solved early: {stats[-1]['solved']}")
    lcm_mcts = copy.deepcopy(case("utility-lcm"))
    lcm_mcts["main"]["scheme"] = {"mcts": {"iterations": 2000, "depth": 6, "time_ms": 60000}}
    p = load_program(lcm_mcts)
    t0 = time.perf_counter()
    s = Session(p, seed=0)
    s.start()
    print(f"LCM with MCTS (2000 iterations, seed 0): c = {s.result} in {fmt_ms(time.perf_counter() - t0)}")


if __name__ == "__main__":
    main()
