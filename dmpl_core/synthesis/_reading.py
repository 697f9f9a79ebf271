"""How synthesis reads the users' unlabelled turns: each by an NLU that never saw its transcript.

An unlabelled user turn gets a pseudo-intent (``pseudo_intent``: the system's next act), and
the search sees the label the policy's NLU would really give its words, read by a classifier
trained on the *other* transcripts. Past ``FOLDS`` transcripts, "the others" are the other
folds: transcript *k* is in fold ``k % FOLDS``, which for a log of at most ``FOLDS`` is
leave one out. A fold's reading of a text depends on nothing else, so a log read as a stream
keeps, per label, each distinct text's first position in each fold (``Texts``), and reads
each fold's distinct texts once (``fold_readings``): nothing of a transcript is kept.
"""

from __future__ import annotations

from collections.abc import Sequence

from dmpl_core.nlu import CHAR_WEIGHT, NEAREST_WEIGHT, ExampleClassifier
from dmpl_core.synthesis.andor import pseudo_intent
from dmpl_core.synthesis.transcripts import Transcript, Turn

FOLDS = 20
"""Cross-reading folds: up to this many transcripts, leave one out."""

THRESHOLDS: tuple[float, ...] = (0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)
"""The classifier thresholds synthesis chooses from (``_log``)."""

Row = tuple[int, str, str]  # an unlabelled user turn: (turn index, pseudo-intent, text)
Rows = list[list[Row]]  # per transcript
Reading = tuple[str | None, float]  # the nearest intent and its score, before any threshold
Readings = list[list[Reading]]  # per row of ``Rows``
Reader = tuple[float, float, float]  # the NLU's (embedding, char_weight, nearest_weight)
DEFAULT_READER: Reader = (0.0, CHAR_WEIGHT, NEAREST_WEIGHT)


def rows_of(t: Transcript) -> list[Row]:
    """A transcript's unlabelled user turns that have a pseudo-intent."""
    return [(i, label, turn.text) for i, turn in enumerate(t.turns)
            if turn.speaker == "user" and not turn.intent and turn.text
            and (label := pseudo_intent(t.turns, i)) is not None]


def kept(reading: Reading, threshold: float) -> str | None:
    """The intent a reading gives at ``threshold`` (``None``: the turn is unread)."""
    guess, score = reading
    return guess if guess is not None and score >= threshold and score > 0.0 else None


def relabelled(t: Transcript, rows: Sequence[Row], read: Sequence[Reading],
               threshold: float) -> Transcript:
    """``t`` with each unlabelled user turn given its reading at ``threshold``."""
    turns = list(t.turns)
    for (i, _, text), reading in zip(rows, read, strict=True):
        turns[i] = Turn("user", kept(reading, threshold), text, turns[i].topic)
    return Transcript(t.id, tuple(turns), t.meta, t.source)


class Texts:
    """The pseudo-labelled texts of a log, as the folds' classifiers need them: per label,
    each distinct text's first position in each fold that has it (positions count rows in
    the log's order), and each fold's distinct texts to read."""

    def __init__(self) -> None:
        self.first: dict[str, dict[str, dict[int, int]]] = {}
        self.to_read: list[dict[str, None]] = [{} for _ in range(FOLDS)]
        self.rows = 0

    def add(self, k: int, rows: Sequence[Row]) -> None:
        """The rows of the log's transcript ``k``."""
        fold = k % FOLDS
        for _, label, text in rows:
            self.first.setdefault(label, {}).setdefault(text, {}).setdefault(fold, self.rows)
            self.to_read[fold].setdefault(text, None)
            self.rows += 1

    def labels(self) -> set[str]:
        return set(self.first)

    def examples(self, fold: int, cap: int | None = None) -> dict[str, list[str]]:
        """What fold ``fold``'s classifier is trained on: each label's distinct texts of the
        other folds in the order they were first said there, the first ``cap`` of them."""
        out: dict[str, list[str]] = {}
        for label, texts in self.first.items():
            ranked = sorted((min(p for f, p in folds.items() if f != fold), text)
                            for text, folds in texts.items() if any(f != fold for f in folds))
            if ranked:
                out[label] = [text for _, text in ranked[:cap]]
        return out


def read_fold(examples: dict[str, list[str]], texts: Sequence[str],
              reader: Reader = DEFAULT_READER) -> list[Reading]:
    """``texts`` read by an NLU trained on ``examples`` with the policy's own reader settings
    (the search sees what the policy will read), at threshold 0: its nearest intent whenever
    anything is similar, and the score says which thresholds would keep it."""
    if not examples:
        return [(None, 0.0)] * len(texts)
    embedding, char_weight, nearest_weight = reader
    nlu = ExampleClassifier(examples, threshold=0.0, embedding_weight=embedding,
                            char_weight=char_weight, nearest_weight=nearest_weight)
    return [nlu.classify(text) for text in texts]


def fold_readings(texts: Texts, folds: int, reader: Reader = DEFAULT_READER,
                  cap: int | None = None) -> list[dict[str, Reading]]:
    """Per fold, the reading of each of its distinct texts by an NLU trained on the other
    folds (``cap``: each label's first ``cap`` texts, as the document keeps them)."""
    from dmpl_core.synthesis._parallel import executor

    jobs = [(texts.examples(f, cap), list(texts.to_read[f]), reader) for f in range(folds)]
    # the folds are independent: on the machine's cores (or a cluster) when it pays
    pool = executor(folds, 10 * texts.rows * folds) if folds > 1 else None
    if pool is None:
        parts = [read_fold(*job) for job in jobs]
    else:
        with pool as running:
            parts = list(running.map(read_fold, *zip(*jobs, strict=True)))
    return [dict(zip(job[1], part, strict=True)) for job, part in zip(jobs, parts, strict=True)]


def unlabelled_rows(transcripts: Sequence[Transcript]) -> Rows:
    """Per transcript, its unlabelled user turns that have a pseudo-intent."""
    return [rows_of(t) for t in transcripts]


def readings(per: Rows, reader: Reader = DEFAULT_READER, cap: int | None = None) -> Readings:
    """Each row of ``per`` (a log's rows, in order) read as ``_log`` reads it."""
    texts = Texts()
    for k, rows in enumerate(per):
        texts.add(k, rows)
    tables = fold_readings(texts, min(len(per), FOLDS), reader, cap)
    return [[tables[k % FOLDS][text] for _, _, text in rows] for k, rows in enumerate(per)]
