"""Ours + Human on cake-vendor (the dissertation's figure 5.6): next-action accuracy and
free-run alignment on test/ for the synthesized policy alone, the hand-written example
alone, and synthesis from the example with some of its statements locked.

    python bench/synthesis_locked.py CAKE_DIR [--seeds K]

The example's acts carry only text; they are given the transcripts' intents as the cake
vendor test does (tests/synthesis/_cake_intents.py). Ours is the mean over seeds 0..K-1.
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dmpl_core import load_program
from dmpl_core.examples import example_path
from dmpl_core.synthesis import PolicyReplayer, Transcript, evaluate, load_transcripts, synthesize
from dmpl_core.validation import parse_json_text
from tests.synthesis._cake_intents import with_intents

PLAN = "/main/@do/3/@fork/11/@fork"  # the example's utility-driven questions
LOCK_SETS = {
    "greeting": [f"{PLAN}/0"],
    "goodbye + flavor questions": ["/main/@do/3/@fork/0", "/main/@do/3/@fork/2",
                                   "/main/@do/3/@fork/10"],
    "sugar-free handling": ["/main/@do/0", "/main/@do/2", "/main/@do/3/@fork/1",
                            "/main/@do/3/@fork/7", f"{PLAN}/2", f"{PLAN}/3", f"{PLAN}/4"],
}


def locked(doc: dict[str, Any], pointers: list[str]) -> dict[str, Any]:
    """``doc`` with the statements at ``pointers`` marked ``[locked]``."""
    out = copy.deepcopy(doc)
    for ptr in pointers:
        node: Any = out
        for part in ptr.strip("/").split("/"):
            node = node[int(part)] if isinstance(node, list) else node[part]
        node["note"] = f"[locked] {node.get('note', '')}".strip()
    return out


def score(doc: dict[str, Any], test: list[Transcript]) -> tuple[float, float]:
    s = evaluate(PolicyReplayer(load_program(doc)), test)["summary"]
    return s["accuracy"], s["alignment"]


def mean_over_seeds(train: list[Transcript], test: list[Transcript], seeds: int,
                    base: dict[str, Any] | None) -> tuple[float, float]:
    runs = [score(synthesize(train, seed=k, base=base).document, test) for k in range(seeds)]
    return sum(r[0] for r in runs) / seeds, sum(r[1] for r in runs) / seeds


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("cake", type=Path)
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    train = load_transcripts([args.cake / "train"])
    test = load_transcripts([args.cake / "test"])
    human = with_intents(parse_json_text(example_path("cake_vendor").read_text("utf-8")))
    rows = [("ours", *mean_over_seeds(train, test, args.seeds, None)),
            ("human", *score(human, test))]
    for name, pointers in LOCK_SETS.items():
        rows.append((f"ours + human ({name})",
                     *mean_over_seeds(train, test, args.seeds, locked(human, pointers))))
    for name, acc, aln in rows:
        print(f"{name:45s} acc {acc:.3f} aln {aln:+.3f}", flush=True)


if __name__ == "__main__":
    main()
