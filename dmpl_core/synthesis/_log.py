"""The log as synthesis keeps it: read as a stream, a pass at a time, and never held whole.

Synthesis needs of the transcripts only what they have in common: the patterns and examples
(``GraphBuilder``), each fold's texts to read (``_reading.Texts``), the counts of the threshold
choice, and the distinct paths through the And-Or graph, each with how many transcripts take
it and their ids. ``read_log`` reads the source up to three times:

1. the graph's patterns, the examples, the texts to read, the typical system utterances and
   the warnings (then each fold's texts are read once, by an NLU that never saw them);
2. when the threshold is to be chosen: each transcript's act steps as every threshold reads
   them, counted per distinct pair of (read, labelled) steps (``_choose``);
3. each transcript's parse graph with pseudo-intents and as its turns are read, merged into
   the distinct pairs of paths (``Log.labelled`` and ``Log.graph`` share their order, so the
   i-th parse graph of each is one group of transcripts).

When the first pass finds order slots (``_slots``: system labels composed from what the
user named), the log is read once more from the start, its system labels templated; a log
without any is read as often as it would be without looking for them.

Reading a list again costs nothing; ``TranscriptFiles`` reads the files again each pass, a
file at a time. A one-shot iterator is kept as a list (it cannot be read again).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, replace

from dmpl_core.errors import DmplError, TranscriptError, TranscriptProblem
from dmpl_core.nlu import DEFAULT_THRESHOLD
from dmpl_core.synthesis._backoff import SAID_GAIN, Context, contexts, loo_hits
from dmpl_core.synthesis._reading import (
    DEFAULT_READER,
    FOLDS,
    THRESHOLDS,
    Reader,
    Reading,
    Texts,
    fold_readings,
    relabelled,
    rows_of,
)
from dmpl_core.synthesis._reread import reread, sites_of
from dmpl_core.synthesis._slots import SlotLearner, SlotScheme, Templated
from dmpl_core.synthesis.andor import AndOrGraph, GraphBuilder, ParseGraph
from dmpl_core.synthesis.emit import MAX_EXAMPLES
from dmpl_core.synthesis.transcripts import Transcript


@dataclass
class Log:
    """What synthesis keeps of a log (``read_log``)."""

    transcripts: int
    labelled: AndOrGraph  # with pseudo-intents: the labels the NLU is trained on
    graph: AndOrGraph  # as the NLU reads the users' words (``labelled`` without pseudo-intents)
    said: dict[str, Counter[str]]  # action label -> its utterances, as often as said
    nlu_labels: set[str]  # the pseudo-intents the policy's NLU may give
    threshold: float
    reader: Reader
    threshold_hits: dict[str, int]
    warnings: list[str]
    slots: SlotScheme | None = None  # the order slots its system labels are templated with


def passes(source: Iterable[Transcript]) -> Iterable[Transcript]:
    """``source`` as something that can be read more than once."""
    return list(source) if iter(source) is source else source


def _warnings(t: Transcript) -> list[str]:
    out = []
    speakers = {x.speaker for x in t.turns}
    if len(speakers) == 1:
        out.append(f"{t.id}: only {next(iter(speakers))} turns")
    if not any(x.speaker == "system" and x.labelled for x in t.turns):
        out.append(f"{t.id}: no labelled system turn, nothing to learn from it")
    return out


class _Again:
    """A later pass over the source, checked to be the first one's transcripts."""

    def __init__(self, source: Iterable[Transcript], ids: Sequence[str]) -> None:
        self.source, self.ids = source, ids

    def __iter__(self) -> Iterator[tuple[int, Transcript]]:
        k = -1
        for k, t in enumerate(self.source):
            if k >= len(self.ids) or t.id != self.ids[k]:
                raise DmplError("the transcripts changed while they were being learned from "
                                f"(transcript {k + 1} is {t.id!r})")
            yield k, t
        if k + 1 != len(self.ids):
            raise DmplError("the transcripts changed while they were being learned from "
                            f"({k + 1} on reading them again, {len(self.ids)} before)")


class _Paths:
    """Parse graphs merged by path: one pair of graphs (labelled, read) per distinct pair."""

    def __init__(self) -> None:
        self.index: dict[object, int] = {}
        self.labelled: list[ParseGraph] = []
        self.read: list[ParseGraph] = []

    def add(self, k: int, labelled: ParseGraph, read: ParseGraph) -> None:
        """The log's transcript ``k`` (``read`` may be ``labelled`` itself)."""
        key = (tuple(labelled.steps), tuple(read.steps), frozenset(labelled.after_gap),
               frozenset(labelled.waits))
        at = self.index.setdefault(key, len(self.labelled))
        if at == len(self.labelled):
            labelled.members = [k]
            read.members = labelled.members if read is labelled else [k]
            self.labelled.append(labelled)
            self.read.append(read)
            return
        for g in {id(g): g for g in (self.labelled[at], self.read[at])}.values():
            g.count += 1
            g.ids.append(labelled.transcript)
            g.members.append(k)


@dataclass
class _Group:
    """Transcripts with the same act steps and the same steps as a threshold reads them."""

    seen: list[Context]
    steps: list[Context]
    count: int = 0


def read_log(source: Iterable[Transcript], pseudo_intents: bool = True,
             nlu_threshold: float | None = None, said_gain: int | None = SAID_GAIN,
             readers: Sequence[Reader] = (DEFAULT_READER,), order_slots: bool = False) -> Log:
    """Read ``source`` (see the module's docstring). ``nlu_threshold``: the classifier's
    threshold, else chosen among ``THRESHOLDS`` and ``readers`` (``_choose``). With
    ``order_slots``, the first pass also learns the order slots (``_slots``); when the log
    has some, it is read again from the start with its system labels templated (a log
    without any is read as often as before)."""
    learner = SlotLearner() if order_slots else None
    builder = GraphBuilder(pseudo_intents)
    texts = Texts()
    said: dict[str, Counter[str]] = {}
    ids: list[str] = []
    warnings: list[str] = []
    # pass 1; without pseudo-intents the labelled graph is the read one, merged right away
    paths = _Paths()
    for k, t in enumerate(source):
        if learner is not None:
            learner.add(t)
        ids.append(t.id)
        warnings.extend(_warnings(t))
        pg = builder.parse(t)
        if not pseudo_intents:
            paths.add(k, pg, pg)
        else:
            texts.add(k, rows_of(t))
        for turn in t.turns:
            if turn.speaker == "system" and turn.labelled and turn.intent and turn.text:
                said.setdefault(turn.intent, Counter())[turn.text.strip()] += 1
    if not ids:
        raise TranscriptError([TranscriptProblem("<input>", "no transcripts to learn from")])
    scheme = learner.scheme() if learner is not None else None
    if scheme is not None:
        log = read_log(Templated(source, scheme), pseudo_intents, nlu_threshold, said_gain,
                       readers)
        return replace(log, slots=scheme)
    if len(ids) == 1:
        warnings.insert(0, "only one transcript: the policy can only replay it")
    threshold = DEFAULT_THRESHOLD if nlu_threshold is None else nlu_threshold
    reader = readers[0]
    hits: dict[str, int] = {}
    nlu_labels = texts.labels()
    if not pseudo_intents:
        graph = builder.graph(paths.labelled)
        return Log(len(ids), graph, graph, said, nlu_labels, threshold, reader, hits, warnings)
    again = _Again(source, ids)
    folds = min(len(ids), FOLDS)
    tables: list[dict[str, Reading]] | None = None
    if texts.rows and len(ids) >= 2:
        if nlu_threshold is None:
            threshold, reader, hits = _choose(again, builder, texts, folds, said_gain, readers)
        tables = fold_readings(texts, folds, reader)
    # pass 3: both parse graphs of each transcript, merged by path
    read_builder = GraphBuilder(pseudo_intents=False)
    for k, t in again:
        seen = t
        if tables is not None:
            rows = rows_of(t)
            table = tables[k % FOLDS]
            seen = relabelled(t, rows, [table[text] for _, _, text in rows], threshold)
        paths.add(k, builder.parse(t, record=False), read_builder.parse(seen))
    labelled = builder.graph(paths.labelled)
    graph = read_builder.graph(paths.read)
    graph.examples = labelled.examples
    return Log(len(ids), labelled, graph, said, nlu_labels, threshold, reader, hits, warnings)


def _choose(again: _Again, builder: GraphBuilder, texts: Texts, folds: int,
            said_gain: int | None, readers: Sequence[Reader]
            ) -> tuple[float, Reader, dict[str, int]]:
    """The classifier threshold and reader settings for the policy, chosen on the training
    transcripts alone (docs/synthesis.md, step 11).

    For each reader and threshold the unlabelled user turns are read by the leave-one-out
    NLU with those settings, keeping each label's first ``MAX_EXAMPLES`` texts as the document
    will (on a large log the other folds hold the very words, and every threshold would read
    the same), and the context back-off predicts every held-out act step from the other
    transcripts' counts (``loo_hits``), each distinct pair of (read, labelled) steps once,
    weighed by how many transcripts have it. The pair with the most correct predictions
    wins; ties go to the first reader listed, then to the threshold nearest the default 0.3,
    then the lower. Returns the threshold, the reader and the hits of each pair (keyed by
    the threshold alone when only one reader is tried)."""
    # the policy's NLU keeps each label's first MAX_EXAMPLES texts; read as it will
    tables = [fold_readings(texts, folds, reader, MAX_EXAMPLES) for reader in readers]
    events = set(builder.events)
    scope = builder.graph([])
    paths: dict[tuple[Context, ...], int] = {}
    # per (reader, threshold): distinct (labelled path, read steps) -> [read, labelled, count]
    groups: list[list[dict[object, _Group]]] = [[{} for _ in THRESHOLDS] for _ in readers]
    for k, t in again:
        pg = builder.parse(t, record=False)
        steps = list(contexts(scope, pg))
        path = paths.setdefault(tuple(steps), len(paths))
        rows = rows_of(t)
        here = sites_of(t, pg, rows)
        for r, table in enumerate(tables):
            read = [table[k % FOLDS][text] for _, _, text in rows]
            for g, threshold in enumerate(THRESHOLDS):
                seen = reread(steps, here, read, threshold, events)
                # a row the readings left as it was is its path's own
                same = (path, None if seen is steps else tuple(seen))
                groups[r][g].setdefault(same, _Group(seen, steps)).count += 1
    best: tuple[int, int, float, float] | None = None
    hits: dict[str, int] = {}
    for rank, reader in enumerate(readers):
        for g, threshold in enumerate(THRESHOLDS):
            reps = list(groups[rank][g].values())
            n = loo_hits([x.seen for x in reps], [x.steps for x in reps], said_gain,
                         [x.count for x in reps])
            hits[f"{threshold:g}" if len(readers) == 1
                 else "/".join(f"{x:g}" for x in (*reader, threshold))] = n
            key = (-n, rank, abs(threshold - DEFAULT_THRESHOLD), threshold)
            if best is None or key < best:
                best = key
    assert best is not None
    return best[3], readers[best[1]], hits
