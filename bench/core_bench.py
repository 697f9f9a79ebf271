"""Core interpreter numbers (issue 2): turn latency, LCM, persistence, statements per second."""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _util import fmt_ms, median_seconds

from dmpl_core import Session, load_program

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "tests" / "core" / "conformance"
EXAMPLES = ROOT / "examples"


def program_of(path: Path) -> Any:
    doc = json.loads(path.read_text())
    return load_program(doc["program"] if "program" in doc and "steps" in doc else doc)


def turn_latency(name: str, program: Any, inputs: list[str]) -> None:
    """Median time of one turn over whole conversations replayed many times."""
    times: list[float] = []
    for _ in range(200):
        s = Session(program)
        t = time.perf_counter()
        s.start()
        times.append(time.perf_counter() - t)
        for text in inputs:
            t = time.perf_counter()
            s.input(text=text)
            times.append(time.perf_counter() - t)
    times.sort()
    print(f"{name}: turn median {fmt_ms(statistics.median(times))}, p95 {fmt_ms(times[int(len(times) * 0.95)])}"
          f"  (target < 1 ms median)")


def lcm() -> None:
    program = program_of(CASES / "utility-lcm.json")

    def solve(merge: bool) -> None:
        s = Session(program)
        s.transpositions = merge
        s.start()
        assert s.result == 24, s.result

    merged = median_seconds(lambda: solve(True), repeat=5, warmup=1)
    plain = median_seconds(lambda: solve(False), repeat=3, warmup=0)
    print(f"LCM (depth-6 lookahead) solved in {fmt_ms(merged)} (target < 500 ms); "
          f"without the transposition table {fmt_ms(plain)}: speedup x{plain / merged:.1f}")
    gcd = program_of(CASES / "utility-gcd.json")
    print(f"GCD (depth 3) solved in {fmt_ms(median_seconds(lambda: Session(gcd).start(), repeat=20))}")


def persistence(name: str, program: Any, inputs: list[str]) -> None:
    s = Session(program)
    s.start()
    for text in inputs:
        s.input(text=text)

    def round_trip() -> None:
        Session.from_state(program, json.loads(json.dumps(s.to_state())))

    print(f"{name}: state persisted and restored (to JSON text and back) in "
          f"{fmt_ms(median_seconds(round_trip, repeat=500))} (target < 0.2 ms)")


def straight_line() -> None:
    n = 20_000
    body = [{"@set": "`x`", "val": ["+", "x", 1]} for _ in range(n)]
    program = load_program({"dmpl": "1.0", "fluents": {"x": 0},
                            "main": {"@do": [*body, {"await": ["input"], "@pop": "x"}]}})
    from dmpl_core import Limits

    limits = Limits(max_steps=n + 10)

    def run() -> None:
        s = Session(program, limits=limits)
        s.start()
        assert s.variables["x"] == n

    secs = median_seconds(run, repeat=7)
    print(f"straight-line program: {n / secs:,.0f} statements per second (target >= 200,000)")


def main() -> None:
    trivia = CASES / "planet-trivia-correct.json"
    cake = EXAMPLES / "cake_vendor.json"
    turn_latency("planet trivia", program_of(trivia), ["Saturn", "Mars", "Jupiter"])
    if cake.exists():
        turn_latency("cake vendor", program_of(cake), ["sponge cake", "chocolate", "Alexis", "yes"])
    turn_latency("cake vendor (reduced)", program_of(CASES / "utility-cake-vendor.json"), ["sponge", "chocolate"])
    lcm()
    persistence("planet trivia", program_of(trivia), ["Saturn"])
    if cake.exists():
        persistence("cake vendor", program_of(cake), ["sponge cake"])
    persistence("cake vendor (reduced)", program_of(CASES / "utility-cake-vendor.json"), ["sponge"])
    straight_line()


if __name__ == "__main__":
    main()
