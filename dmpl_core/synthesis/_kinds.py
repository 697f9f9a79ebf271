"""A searched rule answers only the kinds of input it was seen to apply to in training.

The search scores rules on the training transcripts alone. Where a backend event never
arrives in some situation (its answers follow the system's queries), a rule for the user's
turns there costs a literal less without "the user's" (``USER``) and scores the same, so
the search drops it; the rule then also answers a backend event there, which it was never
seen to do. A policy meets such an event as soon as it acts where the log did not (it
informs where the log queried, and the backend's answer to the log's query arrives):
on simulated weather logs a rule "after the forecast, after any input → goodbye", learned
from user turns, said goodbye to the backend's answer, and every turn after that went
wrong (docs/synthesis.md, "Left (issue 15)"). Restricted to the user's turns, the event
falls through to the layers that count what followed that event.
"""

from __future__ import annotations

from collections.abc import Sequence

from dmpl_core.synthesis._model import ANY, NONE, SURE, UNREAD, USER, WAIT, Compiled, Rule
from dmpl_core.synthesis.andor import AndOrGraph


def kinds_seen(graph: AndOrGraph, rules: Sequence[Rule]) -> list[Rule]:
    """``rules`` with ``USER`` added to each rule that can answer a backend event but, at
    every training step where its conditions held, had a user's turn before it (so the
    rule applies where it did in training, and nowhere else on the training steps)."""
    if not graph.events:
        return list(rules)
    c = Compiled(graph)
    user, none_bit = c.bit[USER], c.bit[NONE]
    events = [c.in_mask[e] for e in sorted(graph.events) if e in c.in_mask]
    # the bits an input makes visible (the rest are the state's: steps, done, heard)
    input_bits = sum(b for k, b in c.bit.items()
                     if k in (ANY, NONE, USER, UNREAD, SURE) or k.startswith(("in:", "inp:")))
    # every state before an observed act or a wait (a set: a log repeats its paths)
    points = {s for g in graph.graphs for _pid, s in c.situations(g.steps)}
    points |= {s for g in graph.graphs for s in c.waits(g.steps, g.waits)}
    out = []
    for r in rules:
        must, mustnot = c.mask(r.must), c.mask(r.mustnot)
        # the rule's input conditions, against each event's visible bits
        inputs = must & input_bits
        # a rule that tests nothing but an input comes after the layer of each kind of input
        # alone (``_backoff.layered``), which answers every event of training by its own
        # evidence: it stays there
        bare = r.must <= {ANY, NONE} and not r.mustnot
        answers_event = not bare and r.pattern != WAIT and USER not in r.must | r.mustnot and any(
            inputs & ~vis == 0 and not mustnot & vis for vis in events)
        if not answers_event:
            out.append(r)
            continue
        held = [s for s in points if s & must == must and not s & mustnot]
        if held and all(s & user and not s & none_bit for s in held):
            # "the user's turn" implies an input: the plainer condition replaces "any input"
            out.append(Rule(r.pattern, (r.must - {ANY}) | {USER}, r.mustnot - {NONE}))
        else:
            out.append(r)
    return out
