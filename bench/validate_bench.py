"""Benchmark: validating a ~1 MB policy document (many components and statements).

Prints the document size, the number of statements and the median validation time.
"""

from __future__ import annotations

import json
import statistics
import time
from typing import Any

from dmpl_core.validation import validate


def _component(i: int) -> dict[str, Any]:
    """One realistic component: a question, a fork over answers, counters, an operator."""
    name = f"Topic-{i}"
    return {
        "@do": [
            {"@def": ["", f"`score{i}`", "`x`"],
             "val": {"@pop": ["+", ["*", "x", 2], ["len", "history"]]}},
            {"once": True, "@set": f"`{name}-asked`", "val": False},
            {"@act": {"`object`": "`tutor`", "`say`": f"`Question number {i}?`"}},
            {
                "await": ["input"],
                "@fork": [
                    {"if": ["input", f"`answer.{i}`"], "@do": [
                        {"@act": f"`Right, {i} it is.`"},
                        {"@set": "`score`", "val": [f"`score{i}`", "score"]},
                        {"@set": ["", "`last`", "`history`"],
                         "val": ["", i, ["++", "history", ["", i]]]},
                    ]},
                    {"if": ["&&", ["input"], ["<", "wrong", 3]], "@do": [
                        {"@act": ["+", "`Not quite: `", ["get", "`text`", "_input"]]},
                        {"@set": "`wrong`", "val": ["+", 1, "wrong"]},
                        {"@hop": 2},
                    ]},
                    {"@pop": ["edit", {"`topic`": f"`{name}`"}, "score", "`score`"]},
                ],
            },
        ]
    }


def build(target_bytes: int = 1_000_000) -> dict[str, Any]:
    components: dict[str, Any] = {}
    doc: dict[str, Any] = {
        "dmpl": "1.0",
        "name": "validation benchmark",
        "fluents": {"score": 0, "wrong": 0, "history": [], "last": None},
        "utility": [{"if": [">", "score", 10], "reward": 1}],
        "components": components,
        "main": {"@do": []},
    }
    i = 0
    while len(json.dumps(doc)) < target_bytes:
        for _ in range(50):
            components[f"Topic-{i}"] = _component(i)
            doc["main"]["@do"].append({"@run": f"`Topic-{i}`", "args": ["", i]})
            i += 1
    return doc


def build_unbound(target_bytes: int = 1_000_000) -> dict[str, Any]:
    """A worst case for warnings: thousands of distinct misspelt names, thousands bound."""
    stmts: list[Any] = [{"await": ["input"], "@pop": None}]
    i = 0
    while len(json.dumps(stmts)) < target_bytes:
        for _ in range(500):
            stmts.append({"@set": f"`Counter-{i}`", "val": ["+", 1, f"Countr-{i}"]})
            stmts.append({"@act": [f"lenn{i}", f"counter_{i}"]})
            i += 1
    return {"@do": stmts}


def _median_ms(doc: Any, runs: int) -> tuple[float, float]:
    wall: list[float] = []
    cpu: list[float] = []
    for _ in range(runs):
        t0, c0 = time.perf_counter(), time.process_time()
        validate(doc)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall) * 1000, statistics.median(cpu) * 1000


def _count_statements(node: Any) -> int:
    if isinstance(node, dict):
        return sum(_count_statements(v) for v in node.values()) + (
            1 if any(k.startswith("@") for k in node) else 0)
    if isinstance(node, list):
        return sum(_count_statements(v) for v in node)
    return 0


def main() -> None:
    doc = build()
    size = len(json.dumps(doc))
    report = validate(doc)
    assert report.valid, report.errors[:3]
    wall, cpu = _median_ms(doc, 21)
    print(f"validate: {size / 1e6:.2f} MB document, {len(doc['components'])} components, "
          f"{_count_statements(doc)} statements, {len(report.warnings)} warnings")
    # CPU time is steadier than wall time when other jobs share the cores
    print(f"validate: median {wall:.1f} ms wall ({cpu:.1f} ms CPU) over 21 runs")
    bad = build_unbound()
    warned = len(validate(bad).warnings)
    wall, cpu = _median_ms(bad, 5)
    print(f"validate: {len(json.dumps(bad)) / 1e6:.2f} MB of misspelt names "
          f"({warned} warnings shown, capped): median {wall:.1f} ms wall ({cpu:.1f} ms CPU)")

if __name__ == "__main__":
    main()
