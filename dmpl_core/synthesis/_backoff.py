"""Context rules: a back-off decision list over the dialogue history, read off the parse graphs.

For every act step of a parse graph its *context* is the pattern before it (``last_act``),
the one before that (``prev_act``) and the kind of input between them: an event's label, a
user turn, or no input (a continuation). The layers, most specific first:

1. user turn with a label (real, or the NLU's leave-one-out guess) after ``last_act``: the
   patterns that followed; kept only when leave-one-transcript-out prediction shows that the
   label helps (below);
2. (``prev_act``, ``last_act``, kind of input);
3. (``last_act``, kind of input);
4. kind of input alone (never for a continuation: a policy would babble).

``synthesize`` puts the searched rules between layers 3 and 4 (see ``layered``).

Within a layer the most frequent pattern comes first (ties: the pattern seen more often
overall), so the greedy fork predicts what an N-gram with back-off would, and the other
patterns stay eligible for teacher forcing. An unlabelled system turn breaks the context:
what came before it is not what the next act followed.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass

from dmpl_core.synthesis._model import ANY, NONE, PREV_START, START, USER, Rule
from dmpl_core.synthesis.andor import ANY_INPUT, AndOrGraph, ParseGraph

GAP = -1  # the context after an unlabelled system turn: unknown
Prev = int | None  # a pattern index, None at the start, GAP when unknown


@dataclass(frozen=True)
class Context:
    """What one observed act step followed."""

    prev: Prev
    last: Prev
    kind: str  # an input key: ``in:<event>``, USER or NONE
    label: str | None  # the user turn's label (None: no label, or not a user turn)
    pattern: int


def contexts(graph: AndOrGraph, pg: ParseGraph) -> Iterator[Context]:
    """The context of every act step of one parse graph."""
    prev: Prev = None
    last: Prev = None
    label: str | None = None
    for i, (kind, value) in enumerate(pg.steps):
        if kind == "input":
            label = str(value)
            continue
        if i in pg.after_gap:
            prev = last = GAP
        if label is None:
            key, said = NONE, None
        elif label in graph.events:
            key, said = f"in:{label}", None
        else:
            key, said = USER, (None if label == ANY_INPUT else label)
        yield Context(prev, last, key, said, int(value))
        prev, last, label = last, int(value), None


def _at(p: Prev) -> str:
    return START if p is None else f"at:{p}"


def _prev(p: Prev) -> str:
    return PREV_START if p is None else f"prev:{p}"


def _majority(counts: Counter[int] | None, minus: Counter[int] | None = None) -> int | None:
    """The most frequent pattern (ties: the lowest index) of ``counts - minus``."""
    if counts is None:
        return None
    best: tuple[int, int] | None = None
    for pid, n in counts.items():
        n -= minus[pid] if minus is not None else 0
        if n > 0 and (best is None or (-n, pid) < best):
            best = (-n, pid)
    return None if best is None else best[1]


def _tally(rows: list[Context], key: Callable[[Context], object]) -> dict[object, Counter[int]]:
    out: dict[object, Counter[int]] = {}
    for c in rows:
        k = key(c)
        if k is not None:
            out.setdefault(k, Counter())[c.pattern] += 1
    return out


def _label_key(c: Context) -> object:
    return None if c.label is None or c.last == GAP else (c.last, c.label)


def _two_key(c: Context) -> object:
    return (c.last, c.kind)


def gains(per: list[list[Context]], fine: Callable[[Context], object],
          coarse: Callable[[Context], object]) -> Counter[object]:
    """Leave one transcript out: for each ``fine`` context, how many more of the held-out
    transcript's next patterns its majority predicts than its ``coarse`` context's does."""
    everything = [c for rows in per for c in rows]
    all_fine, all_coarse = _tally(everything, fine), _tally(everything, coarse)
    out: Counter[object] = Counter()
    for held in per:
        own_fine, own_coarse = _tally(held, fine), _tally(held, coarse)
        for c in held:
            key = fine(c)
            if key is None:
                continue
            guess = _majority(all_fine.get(key), own_fine.get(key))
            if guess is not None:
                back = coarse(c)
                fallback = _majority(all_coarse.get(back), own_coarse.get(back))
                out[key] += (guess == c.pattern) - (fallback == c.pattern)
    return out


def context_rules(graph: AndOrGraph, guessed: Collection[str] = ()) -> list[Rule]:
    """The context decision list, in priority order. ``guessed`` are the labels that the NLU
    guessed (unlabelled user turns): their rules need a positive leave-one-out gain, while a
    real label's rule is kept unless leaving transcripts out shows that it hurts."""
    per = [list(contexts(graph, pg)) for pg in graph.graphs]
    label_gain = gains(per, _label_key, _two_key)
    by_label: Counter[tuple[Prev, str, int]] = Counter()
    by_three: Counter[tuple[Prev, Prev, str, int]] = Counter()
    by_two: Counter[tuple[Prev, str, int]] = Counter()
    by_kind: Counter[tuple[str, int]] = Counter()
    overall: Counter[int] = Counter()
    for c in (c for rows in per for c in rows):
        overall[c.pattern] += 1
        if c.kind != NONE:
            by_kind[(c.kind, c.pattern)] += 1
        if c.last == GAP:
            continue
        by_two[(c.last, c.kind, c.pattern)] += 1
        if c.prev != GAP:
            by_three[(c.prev, c.last, c.kind, c.pattern)] += 1
        if c.label is not None:
            by_label[(c.last, c.label, c.pattern)] += 1
    ranked: list[tuple[tuple[int, int, int, int], Rule]] = []

    def add(tier: int, n: int, pid: int, keys: set[str]) -> None:
        ranked.append(((tier, -n, -overall[pid], pid), Rule(pid, frozenset(keys))))

    for (last, label, pid), n in by_label.items():
        if label_gain[(last, label)] >= (1 if label in guessed else 0):
            add(0, n, pid, {_at(last), f"in:{label}"})
    for (prev, last, kind, pid), n in by_three.items():
        add(1 if kind.startswith("in:") else 2, n, pid, {_prev(prev), _at(last), kind})
    for (last, kind, pid), n in by_two.items():
        add(3 if kind.startswith("in:") else 4, n, pid, {_at(last), kind})
    for (kind, pid), n in by_kind.items():
        add(5 if kind.startswith("in:") else 6, n, pid, {kind})
    ranked.sort(key=lambda x: x[0])
    return [r for _, r in ranked]


def layered(context: list[Rule], searched: list[Rule]) -> list[Rule]:
    """The final priority order: context layers 1-3, the searched rules that test something,
    context layer 4 (kind of input alone), then the searched rules that test nothing but
    whether there is an input. Searched rules thus speak where the history seen in training
    has nothing to say, and their conditions (done, heard fluents) beat a bare back-off."""
    short = [r for r in context if len(r.must) == 1]
    long = [r for r in context if len(r.must) > 1]
    bare = [r for r in searched if r.must <= {ANY, NONE} and not r.mustnot]
    keyed = [r for r in searched if r not in bare]
    out: list[Rule] = []
    for r in [*long, *keyed, *short, *bare]:
        if r not in out:
            out.append(r)
    return out

