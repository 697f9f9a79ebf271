"""How often each learned rule held in its training transcripts (the notes' evidence).

Each parse graph is walked as the executor walks it (``_model.run_segment``): an input makes
its label visible to the first pass after it and sets the heard fluents; each observed act
step fires its pattern. Before every observed act step, a rule whose conditions hold was
*applicable*; it *held* when the observed pattern is its own. The points where the system
waited (``ParseGraph.waits``) count too: a rule that applied there held only if it waits, so
"held 46 of 47 times" no longer hides the 60 times the logs left the turn to the user.
"""

from __future__ import annotations

from collections.abc import Sequence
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
    ``compiled``'s: graphs built from the same transcripts share them)."""
    masks = [(compiled.mask(r.must), compiled.mask(r.mustnot)) for r in rules]
    out = [Evidence() for _ in rules]
    seen: list[set[str]] = [set() for _ in rules]
    for g in walked.graphs:
        # each observed act step, then each point where the system waited (pattern WAIT)
        points = [*compiled.situations(g.steps),
                  *((WAIT, s) for s in compiled.waits(g.steps, g.waits))]
        for pid, s in points:
            for k, ((must, mustnot), rule, ev) in enumerate(zip(masks, rules, out, strict=True)):
                if s & must == must and not s & mustnot:
                    ev.applicable += 1
                    if rule.pattern == pid:
                        ev.held += 1
                        if g.transcript not in seen[k]:
                            seen[k].add(g.transcript)
                            ev.transcripts += 1
                            if len(ev.sources) < MAX_SOURCES:
                                ev.sources.append(g.transcript)
    return out
