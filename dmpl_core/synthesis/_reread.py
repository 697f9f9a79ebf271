"""The act steps' contexts as the NLU reads the user's words at a threshold, without parsing
the transcripts again (for the threshold choice, ``synthesize._choose_threshold``).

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
from dmpl_core.synthesis.andor import ANY_INPUT, AndOrGraph, turn_label
from dmpl_core.synthesis.transcripts import Transcript

Site = tuple[int, int | None, str]
"""An act step whose input label may change: (context index, the input's row in the
transcript's unlabelled rows or None, the label when it is not a row)."""

Rows = Sequence[Sequence[tuple[int, str, str]]]  # per transcript: (turn index, pseudo-intent, text)


def reread_sites(transcripts: Sequence[Transcript], labelled: AndOrGraph,
                 per: Rows) -> list[list[Site]]:
    """Per transcript, the act steps whose input the NLU reads. ``labelled`` is
    ``build_graph(transcripts, pseudo_intents=True)``, ``per`` its unlabelled rows."""
    out: list[list[Site]] = []
    for t, pg, rows in zip(transcripts, labelled.graphs, per, strict=True):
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
        out.append(sites)
    return out


def reread_steps(labelled_steps: Sequence[list[Context]], sites: Sequence[Sequence[Site]],
                 readings: Sequence[Sequence[tuple[str | None, float]]], threshold: float,
                 events: set[str]) -> list[list[Context]]:
    """``context_steps(build_graph(_relabelled(..., threshold), pseudo_intents=False))``,
    from the labelled graph's contexts (tested to be equal)."""
    out: list[list[Context]] = []
    for steps, here, read in zip(labelled_steps, sites, readings, strict=True):
        if not here:
            out.append(steps)  # nothing read: the same contexts (never changed in place)
            continue
        new = list(steps)
        for j, r, fixed in here:
            if r is None:
                label = fixed
            else:
                guess, score = read[r]
                kept = guess if guess is not None and score >= threshold and score > 0.0 else None
                label = kept if kept and kept != "custom" else ANY_INPUT
            kind, said = input_context(events, label)
            new[j] = replace(new[j], kind=kind, label=said)
        out.append(new)
    return out


def distinct(seen: Sequence[list[Context]], labelled: Sequence[list[Context]],
             path_of: Sequence[int]) -> tuple[list[int], list[int]]:
    """The first transcript of each distinct pair (``seen[k]``, ``labelled[k]``), in the log's
    order, and how many transcripts have it (``loo_hits``'s counts). ``path_of[k]`` numbers
    the distinct ``labelled`` rows."""
    group: dict[tuple[int, tuple[Context, ...] | None], int] = {}
    reps: list[int] = []
    counts: list[int] = []
    for k, steps in enumerate(seen):
        # a row the readings left as it was is that path's own (shared, never copied)
        key = (path_of[k], None if steps is labelled[k] else tuple(steps))
        g = group.setdefault(key, len(reps))
        if g == len(reps):
            reps.append(k)
            counts.append(0)
        counts[g] += 1
    return reps, counts
