"""Transcripts in, policy document out: parse graphs → And-Or graph → Plan-MCMC → DMPL."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from dmpl_core.errors import DmplError, TranscriptError, TranscriptProblem
from dmpl_core.nlu import CHAR_WEIGHT, NEAREST_WEIGHT
from dmpl_core.synthesis._backoff import (
    SAID_GAIN,
    context_layers,
    layered,
)
from dmpl_core.synthesis._kinds import kinds_seen
from dmpl_core.synthesis._log import passes, read_log
from dmpl_core.synthesis._model import Compiled, Read, Rule, run
from dmpl_core.synthesis._reading import Reader
from dmpl_core.synthesis._utterances import typical_texts
from dmpl_core.synthesis.alignment import nw_score
from dmpl_core.synthesis.andor import AndOrGraph
from dmpl_core.synthesis.emit import emit_document, grouped
from dmpl_core.synthesis.locked import base_locks, keep_locked
from dmpl_core.synthesis.mcmc import Options, Progress, search
from dmpl_core.synthesis.transcripts import Transcript

WORK_BUDGET = 4e7  # alignment cells per search: bounds the time on huge transcripts


@dataclass
class Synthesis:
    """A synthesized policy with what the search did."""

    document: dict[str, Any]
    graph: AndOrGraph
    rules: list[Rule]
    report: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def _auto_iterations(graph: AndOrGraph) -> int:
    # the search scores each distinct parse graph once (``mcmc._Problem``): so does the budget
    cells = 0
    for steps in {tuple(g.steps) for g in graph.graphs}:
        n = sum(len(graph.patterns[int(v)].acts) for k, v in steps if k == "act")
        cells += n * n + 10 * len(steps)
    return int(max(100, min(1500, WORK_BUDGET / max(1, cells) / 10)))


def _train_scores(graph: AndOrGraph, rules: Sequence[Rule]) -> list[int]:
    """The alignment score of each parse graph's path (each stands for ``count`` transcripts)."""
    c = Compiled(graph)
    compiled = [(r.pattern, c.mask(r.must), c.mask(r.mustnot)) for r in rules]
    out = []
    for g in graph.graphs:
        # (a label read from text keeps its confidence: a ``Read``)
        inputs = [v if isinstance(v, Read) else str(v) for k, v in g.steps if k == "input"]
        obs = [a for k, v in g.steps if k == "act" for a in graph.patterns[int(v)].acts]
        syn = [a for pid in run(c, compiled, inputs) for a in graph.patterns[pid].acts]
        out.append(nw_score(syn, obs))
    return out


def _total(scores: Sequence[int], counts: Sequence[int]) -> int:
    return sum(s * n for s, n in zip(scores, counts, strict=True))


def _trusted(graph: AndOrGraph, labelled: AndOrGraph, said_gain: int | None,
             sure: set[str], level: float, context: tuple[list[Rule], list[Rule]],
             searched: list[Rule]) -> tuple[tuple[list[Rule], list[Rule]], set[str]]:
    """The confident layer, kept only when it replays the training transcripts better than
    the list without it, their user turns read as the policy would read them (each by a
    classifier that never saw it): ``(context, sure)``, or the list without it and no label.
    A log whose users say one sentence before different acts (a contact centre's "yes",
    "thanks") reads it confidently and is answered by the label alone; there it loses."""
    plain = context_layers(graph, labelled, said_gain, set())
    counts = [g.count for g in graph.graphs]
    with_layer = _total(_train_scores(replace(graph, sure=level),
                                      grouped(layered(context, searched))), counts)
    without = _total(_train_scores(graph, grouped(layered(plain, searched))), counts)
    return (context, sure) if with_layer > without else (plain, set())


def _group_by_topic(graph: AndOrGraph, rules: list[Rule]) -> list[Rule]:
    """Rules sorted by topic (first-seen order) when that keeps the training replay."""
    order: dict[str, int] = {}
    for p in graph.patterns:
        order.setdefault(p.topic, len(order))
    grouped = sorted(rules, key=lambda r: order[graph.patterns[r.pattern].topic])
    if grouped != rules and _train_scores(graph, grouped) == _train_scores(graph, rules):
        return grouped
    return rules


SURE_CONFIDENCE = 0.6
"""The confidence at which synthesis trusts a reading of a pseudo-intent before the history
(``synthesize(nlu_sure=…)``): chosen leave one task out among 0.5, 0.6, 0.7, 0.8 and none
(docs/synthesis.md, "Trusting confident readings")."""

def _goals(graph: AndOrGraph) -> list[int]:
    """Patterns that end a transcript: their done fluents are the utility's goals."""
    goals: dict[int, None] = {}
    for g in graph.graphs:
        acts = [int(v) for k, v in g.steps if k == "act"]
        if acts:
            goals.setdefault(acts[-1], None)
    return list(goals)


def synthesize(
    transcripts: Iterable[Transcript],
    seed: int = 0,
    options: Options | None = None,
    progress: Progress | None = None,
    should_stop: Callable[[], bool] | None = None,
    pseudo_intents: bool = True,
    on_plan: Callable[[int], None] | None = None,
    base: dict[str, Any] | None = None,
    nlu_threshold: float | None = None,
    said_gain: int | None = SAID_GAIN,
    nlu_embedding: float | Sequence[float] = 0.0,
    nlu_blends: Sequence[tuple[float, float]] | None = None,
    nlu_sure: float | None = SURE_CONFIDENCE,
    order_slots: bool = True,
) -> Synthesis:
    """Learn a policy document from transcripts (seeded, deterministic).

    ``transcripts`` is read as a stream, up to three times (``_log``): a list, or a
    ``TranscriptFiles`` that reads its files again each time; a one-shot iterator is kept
    as a list. No transcripts is a ``TranscriptError``.

    Options without ``iterations`` are sized to the transcripts; ``on_plan`` is told the
    total number of search iterations (all chains) before the search starts, for progress bars.
    With a ``base`` policy, its locked statements are kept (``locked.py``); an invalid base
    or a bad lock is a ``ValidationError``. The document's classifier threshold is
    ``nlu_threshold`` when given, else chosen on the transcripts (``_log._choose``).
    ``said_gain`` is the leave-one-out gain a user label needs to be read before the
    history (``_backoff._said_gains``; ``None``: never, the list as it was before).
    ``nlu_embedding`` > 0 reads user turns with the sentence-embedding channel at that
    weight (the ``embeddings`` extra; docs/nlu.md) and writes it into the document; a list
    of weights is chosen among leave one out, with the threshold (``_log._choose``).
    ``nlu_blends`` lists (character weight, nearest-example weight) pairs to choose among
    the same way (default: the classifier's 0.8 and 0.5 only).
    ``nlu_sure`` (0 to 1) trusts confident readings: a user turn that the NLU reads as a
    pseudo-intent with at least that confidence (``_confidence``) is answered by what
    followed that pseudo-intent in training, before the history (``_backoff``, the confident layer;
    default ``SURE_CONFIDENCE``; ``None``: no such rules, the list as it was before), when that
    replays the training transcripts better than the list without it (``_trusted``).
    ``order_slots``: system labels composed from what the user named are learned as
    templates whose slots the policy fills (``_slots``; off by default: leaving one
    cake-vendor conversation out scores lower with it; docs/synthesis.md, "Order slots").
    """
    if nlu_threshold is not None and (isinstance(nlu_threshold, bool)
                                      or not isinstance(nlu_threshold, int | float)
                                      or not 0.0 <= nlu_threshold <= 1.0):
        raise DmplError(f"NLU threshold must be a number from 0 to 1, not {nlu_threshold!r}")
    weights = ([nlu_embedding] if isinstance(nlu_embedding, int | float | bool)
               else list(nlu_embedding))
    for w in weights:
        if isinstance(w, bool) or not isinstance(w, int | float) or not 0.0 <= w <= 1.0:
            raise DmplError(f"NLU embedding weight must be a number from 0 to 1, not {w!r}")
    if not weights:
        raise DmplError("NLU embedding weights: give at least one")
    blends = list(nlu_blends) if nlu_blends is not None else [(CHAR_WEIGHT, NEAREST_WEIGHT)]
    for pair in blends:
        for x in pair:
            if isinstance(x, bool) or not isinstance(x, int | float) or not 0.0 <= x <= 1.0:
                raise DmplError(f"NLU blend weights must be numbers from 0 to 1, not {x!r}")
    if not blends:
        raise DmplError("NLU blends: give at least one")
    if nlu_sure is not None and (isinstance(nlu_sure, bool) or not isinstance(nlu_sure, int | float)
                                 or not 0.0 <= nlu_sure <= 1.0):
        raise DmplError(f"NLU confidence to trust must be a number from 0 to 1, not {nlu_sure!r}")
    readers: list[Reader] = [(float(w), float(c), float(n)) for w in weights for c, n in blends]
    started = time.perf_counter()
    locks = base_locks(base) if base is not None else []
    log = read_log(passes(transcripts), pseudo_intents, nlu_threshold, said_gain, readers,
                   order_slots)
    slots = log.slots
    warnings = log.warnings
    if base is not None and not locks:
        warnings.append("the base policy has no locked statement: nothing of it is kept")
    graph, labelled, threshold, reader = log.graph, log.labelled, log.threshold, log.reader
    if not graph.patterns:
        raise TranscriptError([TranscriptProblem("<input>", "no labelled system turn in any transcript")])
    opts = options or Options()
    iterations = opts.iterations if opts.iterations is not None else _auto_iterations(graph)
    opts = replace(opts, iterations=iterations)
    if on_plan is not None:
        on_plan(iterations * max(1, opts.chains))
    result = search(graph, seed=seed, options=opts, progress=progress, should_stop=should_stop)
    events = graph.events
    # a rule the search learned from user turns does not answer a backend event (``_kinds``)
    searched = _group_by_topic(graph, kinds_seen(graph, result.rules))
    # the label layers count the labels the NLU is trained on, which the executor must know
    # the labels only the NLU gives (pseudo-intents) may be trusted when read confidently
    sure = log.nlu_labels if pseudo_intents and nlu_sure is not None else set()
    context = context_layers(graph, labelled, said_gain, sure)
    graph = replace(graph, nlu_labels=labelled.labels(), sure=None, slots=slots)
    if sure and nlu_sure is not None:
        context, sure = _trusted(graph, labelled, said_gain, sure, float(nlu_sure), context,
                                 searched)
    graph = replace(graph, sure=float(nlu_sure) if sure and nlu_sure is not None else None)
    # situations grouped for the reader: the same choices in every state (``grouped``)
    rules = grouped(layered(context, searched))
    doc = emit_document(graph, rules, events, _goals(graph), nlu_threshold=threshold,
                        texts=typical_texts(log.said), walked=labelled)
    embedding, char_weight, nearest_weight = reader
    extra = {k: v for k, v, default in (("embedding", embedding, 0.0),
                                        ("char_weight", char_weight, CHAR_WEIGHT),
                                        ("nearest_weight", nearest_weight, NEAREST_WEIGHT))
             if v != default}
    if extra:
        doc["nlu"] = {**doc.get("nlu", {}), **extra}
    if base is not None:
        doc, kept_warnings = keep_locked(doc, base, locks)
        warnings.extend(kept_warnings)
    scores = _train_scores(graph, rules)
    report = {
        "seed": seed,
        "options": {**vars(replace(opts))},
        "iterations": result.iterations,
        "accepted": result.accepted,
        "acceptance_rate": result.accepted / max(1, result.iterations),
        "cost": result.cost,
        "history": [list(h) for h in result.history],
        "patterns": len(graph.patterns),
        "transcripts": log.transcripts,
        # the search scores each distinct path once, weighted by how often it occurs
        "distinct_paths": len({tuple(g.steps) for g in graph.graphs}),
        "rules": len(rules),
        "train_alignment": {i: s for g, s in zip(graph.graphs, scores, strict=True)
                            for i in g.ids},
        "seconds": time.perf_counter() - started,
        "warnings": warnings,
        "locked": [x.pointer for x in locks],
        "nlu_threshold": threshold,
        "nlu_embedding": embedding,
        "nlu_blend": [char_weight, nearest_weight],
        "threshold_hits": log.threshold_hits,
        "nlu_sure": graph.sure,
    }
    return Synthesis(doc, graph, rules, report, warnings)
