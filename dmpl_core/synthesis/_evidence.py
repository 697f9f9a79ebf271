"""How often each learned rule held in its training transcripts (the notes' evidence).

Each parse graph is walked as the executor walks it (``_model.run_segment``): an input makes
its label visible to the first pass after it and sets the heard fluents; each observed act
step fires its pattern. Before every observed act step, a rule whose conditions hold was
*applicable*; it *held* when the observed pattern is its own. The points where the system
waited (``ParseGraph.waits``) count too: a rule that applied there held only if it waits, so
"held 46 of 47 times" no longer hides the 60 times the logs left the turn to the user.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

from dmpl_core.synthesis._model import WAIT, Compiled, Rule
from dmpl_core.synthesis.andor import AndOrGraph

MAX_SOURCES = 8
"""Transcripts a note names (the rest are counted): a note stays one line on a large log."""


@dataclass
class Evidence:
    """Of ``applicable`` observed steps where a rule's conditions held, ``held`` were its
    pattern; ``sources`` are the transcripts of those."""

    applicable: int = 0
    held: int = 0
    sources: list[str] = field(default_factory=list)
    transcripts: int = 0
    """How many transcripts it held in; only the first ``MAX_SOURCES`` are ``sources``."""


def evidence(compiled: Compiled, rules: Sequence[Rule], walked: AndOrGraph) -> list[Evidence]:
    """One ``Evidence`` per rule, counted on ``walked``'s parse graphs (its patterns must be
    ``compiled``'s: graphs built from the same transcripts share them). A graph that stands
    for several transcripts (``ParseGraph.count``) counts as each of them."""
    masks = [(compiled.mask(r.must), compiled.mask(r.mustnot)) for r in rules]
    out = [Evidence() for _ in rules]
    held_in: list[list[int]] = [[] for _ in rules]  # the graphs each rule held in
    for at, g in enumerate(walked.graphs):
        # each observed act step, then each point where the system waited (pattern WAIT)
        points = [*compiled.situations(g.steps),
                  *((WAIT, s) for s in compiled.waits(g.steps, g.waits))]
        for pid, s in points:
            for k, ((must, mustnot), rule, ev) in enumerate(zip(masks, rules, out, strict=True)):
                if s & must == must and not s & mustnot:
                    ev.applicable += g.count
                    if rule.pattern == pid:
                        ev.held += g.count
                        if not held_in[k] or held_in[k][-1] != at:
                            held_in[k].append(at)
    for ev, graphs in zip(out, held_in, strict=True):
        ev.transcripts, ev.sources = _named(walked, graphs)
    return out


def _named(walked: AndOrGraph, graphs: Sequence[int]) -> tuple[int, list[str]]:
    """How many distinct transcripts ``graphs`` stand for, and the first ``MAX_SOURCES`` of
    them in the log's order (a graph's ``members`` are its transcripts' positions, ascending;
    none: the graphs are the log's transcripts, in order)."""
    ids: set[str] = set()
    named: list[Iterator[tuple[int, str]]] = []
    for at in graphs:
        g = walked.graphs[at]
        ids.update(g.ids)
        named.append(zip(g.members or [at], g.ids, strict=True))
    sources: list[str] = []
    for _, name in heapq.merge(*named):
        if name not in sources:
            sources.append(name)
            if len(sources) == MAX_SOURCES:
                break
    return len(ids), sources
