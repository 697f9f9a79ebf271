"""The act steps' contexts as the NLU reads the user's words at a threshold, without parsing
the transcripts again (for the threshold choice, ``_log._choose``).

Reading a user turn changes only its input label: a parse graph's patterns, steps and gaps
come from the system turns alone. So the contexts of the graph built from the relabelled
transcripts are the labelled graph's, with the label (and kind) of each act step that
follows a re-read turn replaced. Building that graph once per threshold was most of the
threshold choice's cost at 10 000 transcripts (docs/synthesis.md, "Left (issue 15)").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from dmpl_core.synthesis._backoff import Context, input_context
from dmpl_core.synthesis._reading import Reading, Row, kept
from dmpl_core.synthesis.andor import ANY_INPUT, AndOrGraph, ParseGraph, turn_label
from dmpl_core.synthesis.transcripts import Transcript

Site = tuple[int, int | None, str]
"""An act step whose input label may change: (context index, the input's row in the
transcript's unlabelled rows or None, the label when it is not a row)."""

Rows = Sequence[Sequence[Row]]  # per transcript


def sites_of(t: Transcript, pg: ParseGraph, rows: Sequence[Row]) -> list[Site]:
    """The act steps of ``t`` whose input the NLU reads: ``pg`` is its parse graph with
    pseudo-intents, ``rows`` its unlabelled rows."""
    row_of = {i: r for r, (i, _, _) in enumerate(rows)}
    # every user or event turn is one input step, in order (``andor._runs``)
    inputs = iter([i for i, turn in enumerate(t.turns) if turn.speaker != "system"])
    sites: list[Site] = []
    pending: int | None = None
    j = 0
    for kind, _ in pg.steps:
        if kind == "input":
            pending = next(inputs)
            continue
        if pending is not None:
            r = row_of.get(pending)
            if r is not None:
                sites.append((j, r, ""))
            else:
                # a turn the NLU does not read, whose pseudo-intent the relabelled
                # parse does not give either (a ``custom`` user turn)
                plain = turn_label(t.turns, pending, False)
                if plain != turn_label(t.turns, pending, True):
                    sites.append((j, None, plain))
        pending = None
        j += 1
    return sites


def reread_sites(transcripts: Sequence[Transcript], labelled: AndOrGraph,
                 per: Rows) -> list[list[Site]]:
    """``sites_of`` each transcript. ``labelled`` is ``build_graph(transcripts,
    pseudo_intents=True)``, ``per`` its unlabelled rows."""
    return [sites_of(t, pg, rows)
            for t, pg, rows in zip(transcripts, labelled.graphs, per, strict=True)]


def reread(steps: list[Context], here: Sequence[Site], read: Sequence[Reading],
           threshold: float, events: set[str]) -> list[Context]:
    """One transcript's contexts as the NLU reads it at ``threshold``: ``steps`` itself when
    nothing is read (never changed in place)."""
    if not here:
        return steps
    new = list(steps)
    for j, r, fixed in here:
        if r is None:
            label = fixed
        else:
            got = kept(read[r], threshold)
            label = got if got and got != "custom" else ANY_INPUT
        kind, said = input_context(events, label)
        new[j] = replace(new[j], kind=kind, label=said)
    return new


def reread_steps(labelled_steps: Sequence[list[Context]], sites: Sequence[Sequence[Site]],
                 readings: Sequence[Sequence[Reading]], threshold: float,
                 events: set[str]) -> list[list[Context]]:
    """``context_steps(build_graph(relabelled(..., threshold), pseudo_intents=False))``,
    from the labelled graph's contexts (tested to be equal)."""
    return [reread(steps, here, read, threshold, events)
            for steps, here, read in zip(labelled_steps, sites, readings, strict=True)]
