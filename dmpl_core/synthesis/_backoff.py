"""Context rules: a back-off decision list over the dialogue history, read off the parse graphs.

For every act step of a parse graph its *context* is the pattern before it (``last_act``),
the one before that (``prev_act``) and the kind of input between them: an event's label, a
user turn, or no input (a continuation). The layers, most specific first:

1. user turn with a label after ``last_act``, and a label heard before it in the
   conversation: the patterns that followed, for each such context that leave one
   transcript out predicts strictly better than (``last_act``, label) (``_heard_gains``: an
   earlier "yes" decides what follows a "no"); then
   user turn with a label after ``last_act``: the patterns that followed. The label is the
   one the policy's NLU is trained on (a real label, or for STAR the pseudo-intent), and
   each (``last_act``, label) is kept unless leave-one-transcript-out prediction shows that
   it hurts: the held-out transcript's turns are looked up with the label the NLU gives
   them (below). A user turn that the NLU reads as nothing (no label) is a context of its
   own, (``last_act``, unread), counted on the turns the leave-one-out NLU could not read,
   with the same check and at least two such turns after ``last_act``;
   then the user turn's label alone, for the labels that leave-one-out shows predict
   better than the history where layer 1 has nothing (``_said_gains``, gain >= 1):
   "thanks, that's all" means goodbye after whatever act it follows;
2. (``prev_act``, ``last_act``, kind of input);
3. (``last_act``, kind of input);
4. the user turn's label alone (the other labels): where the history seen in training has
   nothing to say;
5. kind of input alone (never for a continuation: a policy would babble).

With ``sure`` labels (the pseudo-intents, when synthesis is asked to trust confident
readings), the confident layer comes right after the (``last_act``, label) rules of layer 1,
before label first and the history: a user turn read as one of them with a confidence of at
least the graph's ``sure`` level → the patterns that followed that label. A right reading of
``user.X`` is the act X by construction, and confident readings are mostly right.

Waiting is an outcome too. Wherever the system could act with no new input (after an act,
or at the start) and the transcript shows it waiting instead (the user or the backend speaks
next, or the conversation ends: ``ParseGraph.waits``), layers 2 and 3 count ``WAIT`` for that
continuation context; where it is the majority the list gets a rule that waits, which
also keeps the searched rules (after layer 4) from speaking there. Counting only the acts
that follow an act made an act said in the same burst now and then the rule for a point
where the logs mostly leave the turn to the user.

``synthesize`` puts the searched rules between layers 4 and 5 (see ``layered``).

Within a layer the most frequent pattern comes first (ties: the pattern seen more often
overall), so the greedy fork predicts what an N-gram with back-off would, and the other
patterns stay eligible for teacher forcing. An unlabelled system turn breaks the context:
what came before it is not what the next act followed.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Collection, Iterator, Sequence
from dataclasses import dataclass, field

from dmpl_core.synthesis._model import (
    ANY,
    NONE,
    PREV_START,
    START,
    SURE,
    UNREAD,
    USER,
    WAIT,
    Rule,
)
from dmpl_core.synthesis.andor import ANY_INPUT, AndOrGraph, ParseGraph

GAP = -1  # the context after an unlabelled system turn: unknown
SAID_GAIN = 1
"""Leave-one-out gain a label needs to speak before the history (``_said_gains``): it
overrides what the history says, so it must win, not tie (0 and 2 were measured; see
docs/synthesis.md)."""
Prev = int | None  # a pattern index, None at the start, GAP when unknown


@dataclass(frozen=True)
class Context:
    """What one observed act step followed."""

    prev: Prev
    last: Prev
    kind: str  # an input key: ``in:<event>``, USER or NONE
    label: str | None  # the user turn's label (None: no label, or not a user turn)
    pattern: int
    # the labels of the inputs before this one, as labelled: the NLU's reading of the
    # user's words does not change them (``_reread`` keeps them), and only the heard
    # refinement reads them, on the labelled steps (``_heard_gains``)
    heard: frozenset[str] = field(default=frozenset(), compare=False)


def contexts(graph: AndOrGraph, pg: ParseGraph) -> Iterator[Context]:
    """The context of every act step of one parse graph."""
    prev: Prev = None
    last: Prev = None
    label: str | None = None
    heard: set[str] = set()
    before: frozenset[str] = frozenset()
    for i, (kind, value) in enumerate(pg.steps):
        if kind == "input":
            before = frozenset(heard)
            label = str(value)
            if label != ANY_INPUT:
                heard.add(label)
            continue
        if i in pg.after_gap:
            prev = last = GAP
        key, said = (NONE, None) if label is None else input_context(graph.events, label)
        yield Context(prev, last, key, said, int(value), before - {said} if said else before)
        prev, last, label = last, int(value), None


def wait_contexts(pg: ParseGraph) -> Iterator[Context]:
    """The context of every point where the system waited (``ParseGraph.waits``), as a
    continuation whose outcome is ``WAIT``: after an act (or at the start) with no new input,
    the bot either acts again or waits for the user, and both are counted."""
    prev: Prev = None
    last: Prev = None
    for i, (kind, value) in enumerate(pg.steps):
        if i in pg.waits:
            yield Context(prev, last, NONE, None, WAIT)
        if kind == "act":
            if i in pg.after_gap:
                prev = last = GAP
            prev, last = last, int(value)
    if len(pg.steps) in pg.waits:
        yield Context(prev, last, NONE, None, WAIT)


def input_context(events: set[str], label: str) -> tuple[str, str | None]:
    """(kind, label) of the context an input step gives the act after it."""
    if label in events:
        return f"in:{label}", None
    return USER, (None if label == ANY_INPUT else label)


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


Counts = Sequence[int] | None
"""How many transcripts each row of steps stands for (None: one each). Transcripts with the
same steps make the same leave-one-out checks, so a log can be checked on its distinct
steps, each once: the counts weigh the totals and the held-out results, while the held-out
transcript's own counts (what leaving it out removes) stay one copy's."""


def _ones(per: Sequence[object], counts: Counts) -> Sequence[int]:
    return [1] * len(per) if counts is None else counts


def _tally_all(per: Sequence[list[Context]], key: Callable[[Context], object],
               counts: Sequence[int]) -> dict[object, Counter[int]]:
    """``_tally`` of every row of ``per``, each counted ``counts`` times."""
    out: dict[object, Counter[int]] = {}
    for rows, n in zip(per, counts, strict=True):
        for c in rows:
            k = key(c)
            if k is not None:
                out.setdefault(k, Counter())[c.pattern] += n
    return out


def _label_key(c: Context) -> object:
    return None if c.label is None or c.last == GAP else (c.last, c.label)


HeardKey = tuple[Prev, str, str]  # (last_act, the input's label, a label heard before it)


def _heard_keys(c: Context) -> list[HeardKey]:
    if c.label is None or c.last == GAP or c.kind != USER:
        return []
    return [(c.last, c.label, h) for h in sorted(c.heard)]


def _heard_gains(labelled: list[list[Context]], counts: Counts = None) -> Counter[HeardKey]:
    """Leave one transcript out, per (``last_act``, label, a label heard before): how many
    more of the held-out turns its majority predicts than (``last_act``, label)'s, all
    counted and looked up as labelled."""
    weights = _ones(labelled, counts)
    fine: dict[object, Counter[int]] = {}
    for rows, n in zip(labelled, weights, strict=True):
        for c in rows:
            for hk in _heard_keys(c):
                fine.setdefault(hk, Counter())[c.pattern] += n
    coarse = _tally_all(labelled, _label_key, weights)
    out: Counter[HeardKey] = Counter()
    for k, held in enumerate(labelled):
        n = weights[k]
        own_fine: dict[object, Counter[int]] = {}
        for c in held:
            for key in _heard_keys(c):
                own_fine.setdefault(key, Counter())[c.pattern] += 1
        own_coarse = _tally(held, _label_key)
        for c in held:
            back = _label_key(c)
            for key in _heard_keys(c):
                guess = _majority(fine.get(key), own_fine.get(key))
                if guess is not None:
                    fallback = _majority(coarse.get(back), own_coarse.get(back))
                    out[key] += n * ((guess == c.pattern) - (fallback == c.pattern))
    return out


def _unread_key(c: Context) -> object:
    return (c.last, UNREAD) if c.kind == USER and c.label is None and c.last != GAP else None


def _two_key(c: Context) -> object:
    return (c.last, c.kind)


def gains(per: list[list[Context]], fine: Callable[[Context], object],
          coarse: Callable[[Context], object],
          seen: Sequence[list[Context]] | None = None, counts: Counts = None) -> Counter[object]:
    """Leave one transcript out: for each ``fine`` context, how many more of the held-out
    transcript's next patterns its majority predicts than its ``coarse`` context's does.
    ``seen`` are the same steps as ``per`` as the policy will see them (the labels its NLU
    gives): the held-out steps are looked up by those, the counts are those of ``per``."""
    weights = _ones(per, counts)
    all_fine, all_coarse = _tally_all(per, fine, weights), _tally_all(per, coarse, weights)
    out: Counter[object] = Counter()
    for k, held in enumerate(per):
        n = weights[k]
        own_fine, own_coarse = _tally(held, fine), _tally(held, coarse)
        for c in (seen[k] if seen is not None else held):
            key = fine(c)
            if key is None:
                continue
            guess = _majority(all_fine.get(key), own_fine.get(key))
            if guess is not None:
                back = coarse(c)
                fallback = _majority(all_coarse.get(back), own_coarse.get(back))
                out[key] += n * ((guess == c.pattern) - (fallback == c.pattern))
    return out


def context_steps(graph: AndOrGraph) -> list[list[Context]]:
    """The contexts of every act step, per parse graph."""
    return [list(contexts(graph, pg)) for pg in graph.graphs]


@dataclass(frozen=True)
class _Checks:
    """The leave-one-out checks that decide which label and unread contexts the decision
    list keeps (the same for the list and for ``loo_hits``, which scores it)."""

    label_gain: Counter[object]
    unread_gain: Counter[object]
    unread_turns: Counter[Prev]  # one turn is not a majority: at least two
    said_gain: Counter[object]  # label alone against the history, where layer 1 is silent
    said_needs: int | None  # the gain a label needs to come first (None: never)
    heard_gain: Counter[HeardKey]  # (last_act, label, heard before) against (last_act, label)

    def keeps_label(self, key: object) -> bool:
        """``key``: a (``last_act``, label) context."""
        return self.label_gain[key] >= 0

    def keeps_heard(self, key: HeardKey) -> bool:
        """A (``last_act``, label, heard before) context: it must win, not tie."""
        return self.heard_gain[key] > 0

    def keeps_unread(self, last: Prev) -> bool:
        return self.unread_gain[(last, UNREAD)] >= 0 and self.unread_turns[last] >= 2

    def keeps_said(self, label: object) -> bool:
        """Whether the label alone speaks before the history (it must win, not tie)."""
        return self.said_needs is not None and self.said_gain[label] >= self.said_needs


def _checks(seen: list[list[Context]], labelled: list[list[Context]],
            said_gain: int | None = SAID_GAIN, counts: Counts = None) -> _Checks:
    """``seen``: the steps with the labels the NLU gives; ``labelled``: the same steps with
    the labels it is trained on."""
    label_gain = gains(labelled, _label_key, _two_key, seen, counts)
    unread_turns: Counter[Prev] = Counter()
    for rows, n in zip(seen, _ones(seen, counts), strict=True):
        for c in rows:
            if _unread_key(c) is not None:
                unread_turns[c.last] += n
    return _Checks(
        label_gain,
        gains(seen, _unread_key, _two_key, counts=counts),
        unread_turns,
        _said_gains(seen, labelled, label_gain, counts) if said_gain is not None else Counter(),
        said_gain,
        _heard_gains(labelled, counts),
    )


def _said_gains(seen: list[list[Context]], labelled: list[list[Context]],
                label_gain: Counter[object], counts: Counts = None) -> Counter[object]:
    """Leave one transcript out, per label: on the held-out user turns that layer 1 does
    not answer (no kept (``last_act``, reading) context in the other transcripts), how many
    more next patterns the reading's label-alone majority predicts than the history's
    ((``prev_act``, ``last_act``, kind), else (``last_act``, kind)). Turns whose history is
    new are not counted: there the label alone speaks anyway (layer 4)."""
    weights = _ones(labelled, counts)
    keys = (_label_key, _said_key, _three_key, _hist_two_key)
    totals = [_tally_all(labelled, key, weights) for key in keys]
    out: Counter[object] = Counter()
    for k, held in enumerate(seen):
        n = weights[k]
        own = [_tally(labelled[k], key) for key in keys]

        def guess(i: int, c: Context, own: list[dict[object, Counter[int]]] = own) -> int | None:
            at = keys[i](c)
            return None if at is None else _majority(totals[i].get(at), own[i].get(at))

        for c in held:
            if c.label is None or c.kind != USER:
                continue
            lk = _label_key(c)
            if lk is not None and label_gain[lk] >= 0 and guess(0, c) is not None:
                continue
            said = guess(1, c)
            back = guess(2, c)
            if back is None:
                back = guess(3, c)
            if said is None or back is None:
                continue
            out[c.label] += n * ((said == c.pattern) - (back == c.pattern))
    return out


def _hist_two_key(c: Context) -> object:
    return None if c.last == GAP else (c.last, c.kind)


def _three_key(c: Context) -> object:
    return None if GAP in (c.prev, c.last) else (c.prev, c.last, c.kind)


def _said_key(c: Context) -> object:
    return c.label


def _kind_key(c: Context) -> object:
    return None if c.kind == NONE else c.kind


def loo_hits(seen: list[list[Context]], labelled: list[list[Context]],
             said_gain: int | None = SAID_GAIN, counts: Counts = None) -> int:
    """Leave one transcript out: how many held-out act steps the context back-off predicts.

    ``seen`` are the steps with the labels the NLU gives the held-out text, ``labelled`` the
    same steps with the labels it is trained on. Each held-out step is predicted by the
    majority of the other transcripts' counts in the first context that has one, in the order
    of the decision list: (``last_act``, label) counted on ``labelled`` and looked up by the
    reading, or (``last_act``, unread) for a turn the NLU cannot read (counted on ``seen``),
    each only when the list keeps it (the same leave-one-out checks as ``context_layers``);
    then (``prev_act``, ``last_act``, kind), (``last_act``, kind), the label alone, the kind
    alone. This is how the policy's NLU threshold is chosen: it decides the readings.
    ``counts``: how many transcripts each row stands for (``Counts``)."""
    checks = _checks(seen, labelled, said_gain, counts)

    def kept_label(c: Context) -> object:
        key = _label_key(c)
        return key if key is not None and checks.keeps_label(key) else None

    def kept_unread(c: Context) -> object:
        key = _unread_key(c)
        return key if key is not None and checks.keeps_unread(c.last) else None

    def kept_said(c: Context) -> object:
        return c.label if c.kind == USER and checks.keeps_said(c.label) else None

    heard_totals: Counter[object] = Counter()
    for rows, n in zip(labelled, _ones(labelled, counts), strict=True):
        for c in rows:
            for hk in _heard_keys(c):
                heard_totals[hk] += n

    def kept_heard(c: Context) -> object:
        # the rule the list takes first: the kept context seen most often
        kept = [hk for hk in _heard_keys(c) if checks.keeps_heard(hk)]
        return max(kept, key=lambda hk: heard_totals[hk]) if kept else None

    fine_label = (kept_label, labelled)
    layers = [(kept_heard, labelled), fine_label, (kept_unread, seen), (kept_said, labelled),
              (_three_key, labelled),
              (lambda c: None if c.last == GAP else _two_key(c), labelled),
              (_said_key, labelled), (_kind_key, labelled)]
    weights = _ones(seen, counts)
    totals = [_tally_all(src, key, weights) for key, src in layers]
    hits = 0
    for k, held in enumerate(seen):
        n = weights[k]
        own = [_tally(src[k], key) for key, src in layers]
        for c in held:
            for (key, _), total, mine in zip(layers, totals, own, strict=True):
                at = key(c)
                if at is None:
                    continue
                guess = _majority(total.get(at), mine.get(at))
                if guess is not None:
                    hits += n * (guess == c.pattern)
                    break
    return hits


def context_layers(graph: AndOrGraph, labelled: AndOrGraph | None = None,
                   said_gain: int | None = SAID_GAIN,
                   sure: Collection[str] = ()) -> tuple[list[Rule], list[Rule]]:
    """The context decision list in priority order, as (layers 1-4, layer 5).

    ``graph``'s user labels are those the policy's NLU will give (for STAR: each
    transcript's labels guessed by an NLU trained on the others); ``labelled`` is the same
    transcripts with the labels that NLU is trained on (the pseudo-intents), or ``graph``
    itself. The label layers count ``labelled``; a (``last_act``, label) rule is kept unless
    leaving transcripts out, with the held-out turns read as the NLU reads them, shows that
    it predicts worse than (``last_act``, kind). Each label of ``sure`` also gets the
    confident layer: read with confidence (``SURE``), it speaks after the (``last_act``,
    label) rules and before everything else."""
    per = context_steps(graph)
    per_labelled = per if labelled is None else context_steps(labelled)
    if [[c.pattern for c in rows] for rows in per] != [[c.pattern for c in rows]
                                                        for rows in per_labelled]:
        raise ValueError("the labelled graph must have the same act steps")
    # each parse graph stands for ``count`` transcripts (a log merged by path: ``_log``)
    counts = [pg.count for pg in graph.graphs]
    checks = _checks(per, per_labelled, said_gain, counts)
    by_unread: Counter[tuple[Prev, int]] = Counter()
    for rows, n in zip(per, counts, strict=True):
        for c in rows:
            if _unread_key(c) is not None:
                by_unread[(c.last, c.pattern)] += n
    by_label: Counter[tuple[Prev, str, int]] = Counter()
    by_heard: Counter[tuple[HeardKey, int]] = Counter()
    by_said: Counter[tuple[str, int]] = Counter()
    by_three: Counter[tuple[Prev, Prev, str, int]] = Counter()
    by_two: Counter[tuple[Prev, str, int]] = Counter()
    by_kind: Counter[tuple[str, int]] = Counter()
    overall: Counter[int] = Counter()
    # the points where the system waited count as continuations too (history layers only:
    # they have no input, so no label or kind-alone context): a continuation that the logs
    # mostly leave to the user becomes a rule that waits, not the act said now and then
    waited = [(c, pg.count) for pg in (labelled or graph).graphs for c in wait_contexts(pg)]
    steps = ((c, n) for rows, n in zip(per_labelled, counts, strict=True) for c in rows)
    for c, n in (*steps, *waited):
        overall[c.pattern] += n
        if c.label is not None:
            by_said[(c.label, c.pattern)] += n
        if c.kind != NONE:
            by_kind[(c.kind, c.pattern)] += n
        if c.last == GAP:
            continue
        by_two[(c.last, c.kind, c.pattern)] += n
        if c.prev != GAP:
            by_three[(c.prev, c.last, c.kind, c.pattern)] += n
        if c.label is not None:
            by_label[(c.last, c.label, c.pattern)] += n
        for hk in _heard_keys(c):
            if checks.keeps_heard(hk):
                by_heard[(hk, c.pattern)] += n
    ranked: list[tuple[tuple[int, int, int, int, int], Rule]] = []

    def add(tier: int, n: int, pid: int, keys: set[str], within: int = 0) -> None:
        ranked.append(((tier, within, -n, -overall[pid], pid), Rule(pid, frozenset(keys))))

    # what was said before refines a (last_act, label) rule, where leaving transcripts out
    # shows it predicts better (an earlier "yes" decides what follows a "no")
    for ((last, label, before), pid), n in by_heard.items():
        add(0, n, pid, {_at(last), f"in:{label}", f"heard:{before}"}, within=-1)
    for (last, label, pid), n in by_label.items():
        if checks.keeps_label((last, label)):
            add(0, n, pid, {_at(last), f"in:{label}"})
    for (last, pid), n in by_unread.items():
        if checks.keeps_unread(last):
            add(0, n, pid, {_at(last), UNREAD})
    # confident readings right after layer 1, which already says what they would where it
    # speaks: the outline still opens with the situated rules
    for (label, pid), n in by_said.items():
        if label in sure:
            add(1, n, pid, {f"in:{label}", SURE})
    for (label, pid), n in by_said.items():
        if checks.keeps_said(label):
            add(2, n, pid, {f"in:{label}"})
    # a wait two acts back says nothing the wait one act back does not, when nothing but
    # waiting followed there: only the (``last_act``) rule is kept, for a readable policy
    top_two: dict[tuple[Prev, str], tuple[int, int, int]] = {}
    for (last, kind, pid), n in by_two.items():
        rank = (-n, -overall[pid], pid)
        top_two[(last, kind)] = min(top_two.get((last, kind), rank), rank)
    acted = {(prev, last, kind) for (prev, last, kind, pid) in by_three if pid != WAIT}
    for (prev, last, kind, pid), n in by_three.items():
        if (pid == WAIT and (prev, last, kind) not in acted
                and top_two.get((last, kind), (0, 0, 0))[2] == WAIT):
            continue
        add(3 if kind.startswith("in:") else 4, n, pid, {_prev(prev), _at(last), kind})
    for (last, kind, pid), n in by_two.items():
        add(5 if kind.startswith("in:") else 6, n, pid, {_at(last), kind})
    for (label, pid), n in by_said.items():
        if not checks.keeps_said(label):
            add(7, n, pid, {f"in:{label}"})
    for (kind, pid), n in by_kind.items():
        add(8 if kind.startswith("in:") else 9, n, pid, {kind})
    ranked.sort(key=lambda x: x[0])
    # a rule that waits matters only where it comes first: behind an act of the same
    # context it is never reached, and waiting is always a choice of the document anyway
    first: set[frozenset[str]] = set()
    kept: list[tuple[tuple[int, int, int, int, int], Rule]] = []
    for key, r in ranked:
        if r.pattern != WAIT or r.must not in first:
            kept.append((key, r))
        first.add(r.must)
    ranked = kept
    upper = [r for key, r in ranked if key[0] <= 7]
    return upper, [r for key, r in ranked if key[0] > 7 and r not in upper]


def context_rules(graph: AndOrGraph, labelled: AndOrGraph | None = None,
                  said_gain: int | None = SAID_GAIN, sure: Collection[str] = ()) -> list[Rule]:
    """The context decision list, in priority order (``context_layers``, all five)."""
    upper, lower = context_layers(graph, labelled, said_gain, sure)
    return [*upper, *lower]


def layered(context: tuple[list[Rule], list[Rule]], searched: list[Rule]) -> list[Rule]:
    """The final priority order: context layers 1-4, the searched rules that test something,
    context layer 5 (kind of input alone), then the searched rules that test nothing but
    whether there is an input. Searched rules thus speak where the history and the label
    seen in training have nothing to say, and their conditions (done, heard fluents) beat a
    bare back-off."""
    upper, lower = context
    bare = [r for r in searched if r.must <= {ANY, NONE} and not r.mustnot]
    keyed = [r for r in searched if r not in bare]
    out: list[Rule] = []
    for r in [*upper, *keyed, *lower, *bare]:
        if r not in out:
            out.append(r)
    return out
