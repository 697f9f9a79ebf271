"""How a learned policy reads: rules, statements a writer sees per rule, the largest rule,
and the bookkeeping kept apart; beside the hand-written cake vendor.

    python bench/readability.py CAKE_DIR STAR_DIR

A *rule* is a branch of a fork that carries a note and does something (the hand-written
policy's handlers and planned actions, a learned policy's rules; not the learned "otherwise
wait" branch, and not a branch that is itself a fork of rules). Its *statements* are the
statements inside it (a one-statement branch counts 1). *Bookkeeping* is the statements in
the learned policy's "What the bot keeps track of" blocks.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path
from typing import Any

from dmpl_core.synthesis import load_transcripts, synthesize
from dmpl_core.synthesis.emit import KEEPS_TRACK

EFFECTS = ("@act", "@set", "@def", "@run", "@use", "@pop", "@hop", "@do", "@fork")
HUMAN = Path(__file__).resolve().parents[1] / "examples" / "cake_vendor.json"


def _children(stmt: Any) -> list[Any]:
    if not isinstance(stmt, dict):
        return []
    for key in ("@do", "@fork"):
        if isinstance(stmt.get(key), list):
            return list(stmt[key])
    return []


def _count(stmt: Any) -> int:
    """The statements in ``stmt``'s subtree, itself included."""
    return 1 + sum(_count(c) for c in _children(stmt))


def _inside(branch: dict[str, Any]) -> int:
    kids = _children(branch)
    return sum(_count(c) for c in kids) if "@do" in branch or "@fork" in branch else 1


def _rules(stmt: Any) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    if isinstance(stmt, dict) and isinstance(stmt.get("@fork"), list):
        for b in stmt["@fork"]:
            nested = isinstance(b, dict) and isinstance(b.get("@fork"), list) and any(
                isinstance(x, dict) and "note" in x for x in b["@fork"])
            if nested:
                out.extend(_rules(b))
            elif isinstance(b, dict) and "note" in b and (_children(b) or not (
                    "@do" in b or "@fork" in b)):
                out.append(b)
        return out
    for c in _children(stmt):
        out.extend(_rules(c))
    return out


def figures(doc: dict[str, Any]) -> dict[str, Any]:
    rules = _rules(doc["main"])
    sizes = [_inside(r) for r in rules]
    keeps = [s for s in _children(doc["main"]) if isinstance(s, dict)
             and str(s.get("note", "")).startswith(KEEPS_TRACK)]
    return {"rules": len(rules), "statements": _count(doc["main"]),
            "per_rule_mean": statistics.mean(sizes) if sizes else 0.0,
            "per_rule_median": statistics.median(sizes) if sizes else 0.0,
            "largest_rule": max(sizes, default=0),
            "bookkeeping": sum(_count(s) for s in keeps), "fluents": len(doc.get("fluents", {}))}


def line(name: str, f: dict[str, Any]) -> str:
    return (f"{name:28s} rules {f['rules']:3d} | statements per rule mean {f['per_rule_mean']:.2f} "
            f"median {f['per_rule_median']:g} largest {f['largest_rule']:2d} | main "
            f"{f['statements']:4d} statements, {f['bookkeeping']:2d} bookkeeping | "
            f"{f['fluents']:2d} fluents")


def report(cake: Path, star: Path) -> None:
    """Print the readability table: learned weather and cake-vendor (seed 0), the human's."""
    print(line("hand-written cake vendor", figures(json.loads(HUMAN.read_text()))), flush=True)
    for name, folder in (("learned cake-vendor", cake / "train"),
                         ("learned weather", star / "weather" / "train")):
        doc = synthesize(load_transcripts([folder]), seed=0).document
        print(line(name, figures(doc)), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("cake", type=Path)
    ap.add_argument("star", type=Path)
    args = ap.parse_args()
    report(args.cake, args.star)


if __name__ == "__main__":
    main()
