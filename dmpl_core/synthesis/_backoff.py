"""Context back-off rules: what followed each (previous pattern, kind of input) in the
parse graphs, most frequent first, then what followed each kind of input alone.

They go below the searched rules, so they only speak where no searched rule applies (an
utterance the NLU cannot place, a context the search left uncovered), the way an N-gram
backs off to a shorter context. The kind of input is the event's label for an event, any
input for a user turn (never the NLU's reading of it), and no input for a continuation.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Collection

from dmpl_core.synthesis._model import ANY, NONE, START, Rule
from dmpl_core.synthesis.andor import AndOrGraph


def context_rules(graph: AndOrGraph, events: Collection[str]) -> list[Rule]:
    """The back-off rules, in priority order (ties: the pattern seen more often overall)."""
    seen: Counter[tuple[int | None, str, int]] = Counter()
    for g in graph.graphs:
        prev: int | None = None
        label: str | None = None
        for kind, value in g.steps:
            if kind == "input":
                label = str(value)
                continue
            key = NONE if label is None else (f"in:{label}" if label in events else ANY)
            seen[(prev, key, int(value))] += 1
            prev, label = int(value), None
    overall: Counter[int] = Counter()
    shorter: Counter[tuple[str, int]] = Counter()
    for (_prev, key, pid), n in seen.items():
        overall[pid] += n
        if key != NONE:  # without a previous pattern, a continuation would babble
            shorter[(key, pid)] += n
    ranked: list[tuple[tuple[int, int, int, int], Rule]] = []
    for (prev, key, pid), n in seen.items():
        at = START if prev is None else f"at:{prev}"
        tier = 0 if key.startswith("in:") else 1  # an event's own rule before any input's
        ranked.append(((tier, -n, -overall[pid], pid), Rule(pid, frozenset({at, key}))))
    for (key, pid), n in shorter.items():
        tier = 2 if key.startswith("in:") else 3
        ranked.append(((tier, -n, -overall[pid], pid), Rule(pid, frozenset({key}))))
    ranked.sort(key=lambda x: x[0])
    return [r for _, r in ranked]
