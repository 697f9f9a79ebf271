"""Transcripts in, policy document out: parse graphs → And-Or graph → Plan-MCMC → DMPL."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from dmpl_core.errors import DmplError, TranscriptError, TranscriptProblem
from dmpl_core.nlu import CHAR_WEIGHT, DEFAULT_THRESHOLD, NEAREST_WEIGHT, ExampleClassifier
from dmpl_core.synthesis._backoff import (
    SAID_GAIN,
    context_layers,
    context_steps,
    layered,
    loo_hits,
)
from dmpl_core.synthesis._kinds import kinds_seen
from dmpl_core.synthesis._model import Compiled, Read, Rule, run
from dmpl_core.synthesis._reread import distinct, reread_sites, reread_steps
from dmpl_core.synthesis._utterances import typical_texts
from dmpl_core.synthesis.alignment import nw_score
from dmpl_core.synthesis.andor import AndOrGraph, build_graph
from dmpl_core.synthesis.emit import MAX_EXAMPLES, emit_document, grouped
from dmpl_core.synthesis.locked import base_locks, keep_locked
from dmpl_core.synthesis.mcmc import Options, Progress, search
from dmpl_core.synthesis.transcripts import Transcript, Turn

WORK_BUDGET = 4e7  # alignment cells per search: bounds the time on huge transcripts


@dataclass
class Synthesis:
    """A synthesized policy with what the search did."""

    document: dict[str, Any]
    graph: AndOrGraph
    rules: list[Rule]
    report: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def _warnings(transcripts: Sequence[Transcript]) -> list[str]:
    out = []
    if len(transcripts) == 1:
        out.append("only one transcript: the policy can only replay it")
    for t in transcripts:
        speakers = {x.speaker for x in t.turns}
        if len(speakers) == 1:
            out.append(f"{t.id}: only {next(iter(speakers))} turns")
        if not any(x.speaker == "system" and x.labelled for x in t.turns):
            out.append(f"{t.id}: no labelled system turn, nothing to learn from it")
    return out


def _auto_iterations(graph: AndOrGraph) -> int:
    # the search scores each distinct parse graph once (``mcmc._Problem``): so does the budget
    cells = 0
    for steps in {tuple(g.steps) for g in graph.graphs}:
        n = sum(len(graph.patterns[int(v)].acts) for k, v in steps if k == "act")
        cells += n * n + 10 * len(steps)
    return int(max(100, min(1500, WORK_BUDGET / max(1, cells) / 10)))


def _train_scores(graph: AndOrGraph, rules: Sequence[Rule]) -> list[int]:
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


def _trusted(graph: AndOrGraph, labelled: AndOrGraph, said_gain: int | None,
             sure: set[str], level: float, context: tuple[list[Rule], list[Rule]],
             searched: list[Rule]) -> tuple[tuple[list[Rule], list[Rule]], set[str]]:
    """The confident layer, kept only when it replays the training transcripts better than
    the list without it, their user turns read as the policy would read them (each by a
    classifier that never saw it): ``(context, sure)``, or the list without it and no label.
    A log whose users say one sentence before different acts (a contact centre's "yes",
    "thanks") reads it confidently and is answered by the label alone; there it loses."""
    plain = context_layers(graph, labelled, said_gain, set())
    with_layer = sum(_train_scores(replace(graph, sure=level), grouped(layered(context, searched))))
    without = sum(_train_scores(graph, grouped(layered(plain, searched))))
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


THRESHOLDS: tuple[float, ...] = (0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)
"""The classifier thresholds synthesis chooses from (``_choose_threshold``)."""

SURE_CONFIDENCE = 0.6
"""The confidence at which synthesis trusts a reading of a pseudo-intent before the history
(``synthesize(nlu_sure=…)``): chosen leave one task out among 0.5, 0.6, 0.7, 0.8 and none
(docs/synthesis.md, "Trusting confident readings")."""

FOLDS = 20
"""Cross-reading folds (``_readings``): up to this many transcripts, leave one out."""

Rows = list[list[tuple[int, str, str]]]  # per transcript: (turn index, pseudo-intent, text)
Readings = list[list[tuple[str | None, float]]]  # per row: the nearest intent and its score
Reader = tuple[float, float, float]  # the NLU's (embedding, char_weight, nearest_weight)
DEFAULT_READER: Reader = (0.0, CHAR_WEIGHT, NEAREST_WEIGHT)


def _unlabelled_rows(transcripts: Sequence[Transcript]) -> Rows:
    """Per transcript, its unlabelled user turns that have a pseudo-intent."""
    per: Rows = []
    for t in transcripts:
        rows = []
        for i, turn in enumerate(t.turns):
            if turn.speaker == "user" and not turn.intent and turn.text:
                label = pseudo_intent(t.turns, i)
                if label is not None:
                    rows.append((i, label, turn.text))
        per.append(rows)
    return per


def _readings(per: Rows, reader: Reader = DEFAULT_READER, cap: int | None = None) -> Readings:
    """Each unlabelled turn read by an NLU trained on the *other* transcripts' pseudo-intents
    (leave one out), as (nearest intent, score) before any threshold: a classifier with
    threshold 0 gives its nearest intent whenever anything is similar, and the score says
    which thresholds would keep it.

    Past ``FOLDS`` transcripts, "the others" are the other folds (transcript *k* is in fold
    ``k % FOLDS``): one classifier per fold instead of one per transcript, so the cost grows
    linearly with the log rather than with its square, and each reading still comes from
    an NLU that never saw the transcript. ``cap``: each label's examples are its first
    ``cap`` distinct texts, as the document keeps them (``emit.MAX_EXAMPLES``)."""
    from dmpl_core.synthesis._parallel import executor

    folds = min(len(per), FOLDS)
    out: Readings = [[] for _ in per]
    # the folds are independent: on the machine's cores (or a cluster) when it pays
    pool = executor(folds, 10 * sum(len(rows) for rows in per) * folds) if folds > 1 else None
    if pool is None:
        parts = [_read_fold(per, folds, f, reader, cap) for f in range(folds)]
    else:
        with pool as running:
            parts = list(running.map(_read_fold, *zip(*[(per, folds, f, reader, cap)
                                                         for f in range(folds)], strict=True)))
    for f, part in enumerate(parts):
        for k, reading in zip(range(f, len(per), folds), part, strict=True):
            out[k] = reading
    return out


def _read_fold(per: Rows, folds: int, f: int, reader: Reader = DEFAULT_READER,
               cap: int | None = None) -> Readings:
    """The readings of fold ``f``'s transcripts by an NLU trained on the other folds (with
    the policy's own reader settings: the search sees what the policy will read)."""
    examples: dict[str, list[str]] = {}
    kept: dict[str, set[str]] = {}
    for j, rows in enumerate(per):
        if j % folds != f:
            for _, label, text in rows:
                if cap is None:
                    examples.setdefault(label, []).append(text)
                    continue
                known = kept.setdefault(label, set())
                if text not in known and len(known) < cap:
                    known.add(text)
                    examples.setdefault(label, []).append(text)
    embedding, char_weight, nearest_weight = reader
    nlu = ExampleClassifier(examples, threshold=0.0, embedding_weight=embedding,
                            char_weight=char_weight, nearest_weight=nearest_weight) \
        if examples else None
    return [[nlu.classify(text) if nlu is not None else (None, 0.0) for _, _, text in per[k]]
            for k in range(f, len(per), folds)]


def _relabelled(transcripts: Sequence[Transcript], per: Rows, readings: Readings,
                threshold: float) -> list[Transcript]:
    """The transcripts with each unlabelled user turn given its leave-one-out reading at
    ``threshold`` (``None`` below it: the turn is unread)."""
    out = []
    for t, rows, read in zip(transcripts, per, readings, strict=True):
        turns = list(t.turns)
        for (i, _, text), (guess, score) in zip(rows, read, strict=True):
            kept = guess if guess is not None and score >= threshold and score > 0.0 else None
            turns[i] = Turn("user", kept, text, turns[i].topic)
        out.append(Transcript(t.id, tuple(turns), t.meta, t.source))
    return out


def _cross_labelled(transcripts: Sequence[Transcript],
                    threshold: float = DEFAULT_THRESHOLD,
                    reader: Reader = DEFAULT_READER) -> list[Transcript]:
    """Unlabelled user turns relabelled by an NLU trained on the *other* transcripts'
    pseudo-intents (leave one out): the search then sees the labels the policy will
    really get on new text, and learns not to lean on pseudo-intents it cannot recover."""
    per = _unlabelled_rows(transcripts)
    if not any(per) or len(transcripts) < 2:
        return list(transcripts)
    return _relabelled(transcripts, per, _readings(per, reader), threshold)


def _choose_threshold(transcripts: Sequence[Transcript], labelled: AndOrGraph,
                      said_gain: int | None = SAID_GAIN,
                      readers: Sequence[Reader] = (DEFAULT_READER,),
                      ) -> tuple[float, Reader, list[Transcript], dict[str, int]]:
    """The classifier threshold (and reader settings) for the policy, chosen on the
    training transcripts alone.

    For each reader of ``readers`` (embedding weight, character weight, nearest-example
    weight) and each threshold of ``THRESHOLDS`` the unlabelled user turns are read by the
    leave-one-out NLU with those settings, keeping each label's first ``MAX_EXAMPLES`` texts
    as the document will (on a large log the other folds hold the very words, and every
    threshold would read the same), and the context back-off predicts every held-out act
    step from the other transcripts' counts (``loo_hits``). The pair with the most
    correct predictions wins; ties go to the first reader listed, then to the threshold
    nearest the default 0.3, then the lower. ``labelled`` is ``build_graph(transcripts)``
    (with pseudo-intents): each threshold's contexts are its own with the readings put in
    (``_reread``), not a parse of the relabelled transcripts. Returns the threshold, the reader, the
    transcripts as the NLU reads them with them, and the hits of each pair (for the report;
    keyed by the threshold alone when only one reader is tried). Without unlabelled user
    turns the defaults are kept."""
    per = _unlabelled_rows(transcripts)
    if not any(per) or len(transcripts) < 2:
        return DEFAULT_THRESHOLD, readers[0], list(transcripts), {}
    per_labelled = context_steps(labelled)
    # the relabelled graphs' contexts, without parsing the transcripts once per threshold
    sites = reread_sites(transcripts, labelled, per)
    paths: dict[tuple[object, ...], int] = {}
    path_of = [paths.setdefault(tuple(steps), len(paths)) for steps in per_labelled]
    best: tuple[int, int, float, float] | None = None
    hits: dict[str, int] = {}
    for rank, reader in enumerate(readers):
        # the policy's NLU keeps each label's first MAX_EXAMPLES texts; read as it will
        readings = _readings(per, reader, MAX_EXAMPLES)
        for threshold in THRESHOLDS:
            seen = reread_steps(per_labelled, sites, readings, threshold, labelled.events)
            # each distinct pair of steps once, weighed by how many transcripts have it
            reps, counts = distinct(seen, per_labelled, path_of)
            n = loo_hits([seen[k] for k in reps], [per_labelled[k] for k in reps], said_gain,
                         counts)
            hits[f"{threshold:g}" if len(readers) == 1
                 else "/".join(f"{x:g}" for x in (*reader, threshold))] = n
            key = (-n, rank, abs(threshold - DEFAULT_THRESHOLD), threshold)
            if best is None or key < best:
                best = key
    assert best is not None
    # the search reads with every example of the other folds, as before (read with the
    # document's examples it lost free-run alignment: docs/synthesis.md "Left (issue 15)")
    reader = readers[best[1]]
    return best[3], reader, _relabelled(transcripts, per, _readings(per, reader), best[3]), hits


def pseudo_intent(turns: Sequence[Turn], i: int) -> str | None:
    """The label synthesis gives the unlabelled user turn ``i``: ``user.<next act>``, the
    system's next labelled act before the user speaks again (``None`` when there is none)."""
    for nxt in turns[i + 1 :]:
        if nxt.speaker != "system":
            return None
        if nxt.labelled and nxt.intent:
            return f"user.{nxt.intent}"
    return None


def _goals(graph: AndOrGraph) -> list[int]:
    """Patterns that end a transcript: their done fluents are the utility's goals."""
    goals: dict[int, None] = {}
    for g in graph.graphs:
        acts = [int(v) for k, v in g.steps if k == "act"]
        if acts:
            goals.setdefault(acts[-1], None)
    return list(goals)


def synthesize(
    transcripts: Sequence[Transcript],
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
) -> Synthesis:
    """Learn a policy document from transcripts (seeded, deterministic).

    Options without ``iterations`` are sized to the transcripts; ``on_plan`` is told the
    total number of search iterations (all chains) before the search starts, for progress bars.
    With a ``base`` policy, its locked statements are kept (``locked.py``); an invalid base
    or a bad lock is a ``ValidationError``. The document's classifier threshold is
    ``nlu_threshold`` when given, else chosen on the transcripts (``_choose_threshold``).
    ``said_gain`` is the leave-one-out gain a user label needs to be read before the
    history (``_backoff._said_gains``; ``None``: never, the list as it was before).
    ``nlu_embedding`` > 0 reads user turns with the sentence-embedding channel at that
    weight (the ``embeddings`` extra; docs/nlu.md) and writes it into the document; a list
    of weights is chosen among leave one out, with the threshold (``_choose_threshold``).
    ``nlu_blends`` lists (character weight, nearest-example weight) pairs to choose among
    the same way (default: the classifier's 0.8 and 0.5 only).
    ``nlu_sure`` (0 to 1) trusts confident readings: a user turn that the NLU reads as a
    pseudo-intent with at least that confidence (``_confidence``) is answered by what
    followed that pseudo-intent in training, before the history (``_backoff``, the confident layer;
    default ``SURE_CONFIDENCE``; ``None``: no such rules, the list as it was before), when that
    replays the training transcripts better than the list without it (``_trusted``).
    """
    if not transcripts:
        raise TranscriptError([TranscriptProblem("<input>", "no transcripts to learn from")])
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
    reader = readers[0]
    started = time.perf_counter()
    locks = base_locks(base) if base is not None else []
    warnings = _warnings(transcripts)
    if base is not None and not locks:
        warnings.append("the base policy has no locked statement: nothing of it is kept")
    graph = labelled = build_graph(transcripts, pseudo_intents=pseudo_intents)
    threshold = DEFAULT_THRESHOLD if nlu_threshold is None else nlu_threshold
    threshold_hits: dict[str, int] = {}
    if pseudo_intents:
        if nlu_threshold is None:
            threshold, reader, relabelled, threshold_hits = _choose_threshold(
                transcripts, labelled, said_gain, readers)
        else:
            relabelled = _cross_labelled(transcripts, nlu_threshold, reader)
        graph = build_graph(relabelled, pseudo_intents=False)
        graph.examples = labelled.examples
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
    sure = ({label for rows in _unlabelled_rows(transcripts) for _, label, _ in rows}
            if pseudo_intents and nlu_sure is not None else set())
    context = context_layers(graph, labelled, said_gain, sure)
    graph = replace(graph, nlu_labels=labelled.labels(), sure=None)
    if sure and nlu_sure is not None:
        context, sure = _trusted(graph, labelled, said_gain, sure, float(nlu_sure), context,
                                 searched)
    graph = replace(graph, sure=float(nlu_sure) if sure and nlu_sure is not None else None)
    # situations grouped for the reader: the same choices in every state (``grouped``)
    rules = grouped(layered(context, searched))
    doc = emit_document(graph, rules, events, _goals(graph), nlu_threshold=threshold,
                        texts=typical_texts(transcripts), walked=labelled)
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
        "transcripts": len(graph.graphs),
        # the search scores each distinct path once, weighted by how often it occurs
        "distinct_paths": len({tuple(g.steps) for g in graph.graphs}),
        "rules": len(rules),
        "train_alignment": {g.transcript: s for g, s in zip(graph.graphs, scores, strict=True)},
        "seconds": time.perf_counter() - started,
        "warnings": warnings,
        "locked": [x.pointer for x in locks],
        "nlu_threshold": threshold,
        "nlu_embedding": embedding,
        "nlu_blend": [char_weight, nearest_weight],
        "threshold_hits": threshold_hits,
        "nlu_sure": graph.sure,
    }
    return Synthesis(doc, graph, rules, report, warnings)
