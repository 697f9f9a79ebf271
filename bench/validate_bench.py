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
    wall: list[float] = []
    cpu: list[float] = []
    for _ in range(21):
        t0, c0 = time.perf_counter(), time.process_time()
        validate(doc)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    print(f"validate: {size / 1e6:.2f} MB document, {len(doc['components'])} components, "
          f"{_count_statements(doc)} statements, {len(report.warnings)} warnings")
    # CPU time is steadier than wall time when other jobs share the cores
    print(f"validate: median {statistics.median(wall) * 1000:.1f} ms wall "
          f"({statistics.median(cpu) * 1000:.1f} ms CPU), "
          f"min {min(wall) * 1000:.1f} ms over {len(wall)} runs")

if __name__ == "__main__":
    main()
