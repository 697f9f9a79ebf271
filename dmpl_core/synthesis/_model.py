"""The program M_Θ as bit masks, and its executor.

A rule is an action pattern guarded by a conjunction of atomic conditions (θ). The
executor is the exact semantics of the emitted DMPL document (see ``emit``): one
greedy fork per pass; a pass sees the input that arrived before it (sensing sets
``heard`` fluents); a fired rule emits its acts and sets ``done``/``at`` fluents;
passes repeat while they make progress, at most ``MAX_BURST`` rule firings per input.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Iterator, Sequence
from dataclasses import dataclass

from dmpl_core.synthesis.andor import ANY_INPUT, AndOrGraph

MAX_BURST = 8
WAIT = -1
"""The pattern of a rule that waits: when it is the first that applies, the pass does nothing
(as the document's last branch), so the rules after it do not speak there."""
START = "at:start"
PREV_START = "prev:start"
ANY = "input:any"
NONE = "input:none"
USER = "input:user"  # an input that is not one of the graph's events
UNREAD = "input:unread"  # a user input without a label: its NLU could not read the text
SURE = "input:sure"  # the input's intent is held with a confidence of at least the graph's ``sure``


class Read(str):
    """An input label the NLU read from text, with its confidence (``_confidence``).
    A plain ``str`` label came with its intent, or is a training example: confidence 1."""

    confidence: float

    def __new__(cls, label: str, confidence: float) -> Read:
        out = super().__new__(cls, label)
        out.confidence = confidence
        return out


def confidence(label: str) -> float:
    """The confidence of an input label (``Read``'s; an unread input has none: 0)."""
    if label == ANY_INPUT:
        return 0.0
    return label.confidence if isinstance(label, Read) else 1.0


@dataclass(frozen=True)
class Rule:
    """Pattern ``pattern`` fires when every key of ``must`` holds and none of ``mustnot``."""

    pattern: int
    must: frozenset[str]
    mustnot: frozenset[str] = frozenset()

    def size(self) -> int:
        return len(self.must) + len(self.mustnot)


def prefixes(label: str) -> list[str]:
    """Proper dot-segment prefixes of a label, longest first."""
    parts = label.split(".")
    return [".".join(parts[:k]) for k in range(len(parts) - 1, 0, -1)]


def matches_prefix(label: str, prefix: str) -> bool:
    """The containment test used by prefix conditions and order slots (mirrored in the DMPL
    output: ``emit._intent_contains``)."""
    return f".{prefix}." in f".{label}."


class Compiled:
    """Bit layout of every condition key of a graph, plus the per-label masks."""

    def __init__(self, graph: AndOrGraph) -> None:
        labels = [x for x in graph.labels() if x != ANY_INPUT]
        prefs = sorted({p for x in labels for p in prefixes(x)})
        n = len(graph.patterns)
        keys = [START, ANY, NONE, USER, PREV_START]
        keys += [f"done:{i}" for i in range(n)] + [f"at:{i}" for i in range(n)]
        keys += [f"prev:{i}" for i in range(n)]
        keys += [f"in:{x}" for x in labels] + [f"inp:{p}" for p in prefs]
        keys += [f"heard:{x}" for x in labels] + [f"heardp:{p}" for p in prefs]
        keys += [UNREAD, SURE]
        self.keys = keys
        self.bit = {k: 1 << i for i, k in enumerate(keys)}
        self.at_all = sum(self.bit[f"at:{i}"] for i in range(n)) | self.bit[START]
        user = self.bit[ANY] | self.bit[USER]
        self.in_mask: dict[str, int] = {ANY_INPUT: user | self.bit[UNREAD]}
        self.heard_mask: dict[str, int] = {ANY_INPUT: 0}
        for x in labels:
            ps = [p for p in prefs if matches_prefix(x, p)]
            kind = self.bit[ANY] if x in graph.events else user
            self.in_mask[x] = kind | self.bit[f"in:{x}"] | sum(self.bit[f"inp:{p}"] for p in ps)
            self.heard_mask[x] = self.bit[f"heard:{x}"] | sum(self.bit[f"heardp:{p}"] for p in ps)
        self.prev_all = sum(self.bit[f"prev:{i}"] for i in range(n)) | self.bit[PREV_START]
        self.fire_mask = [self.bit[f"done:{i}"] | self.bit[f"at:{i}"] for i in range(n)]
        # firing a pattern moves the current step into the previous one
        self.at_to_prev = {self.bit[f"at:{i}"]: self.bit[f"prev:{i}"] for i in range(n)}
        self.at_to_prev[self.bit[START]] = self.bit[PREV_START]
        self.labels = labels
        self.prefixes = prefs
        self.initial = self.bit[START] | self.bit[PREV_START]
        self.sure = graph.sure

    def fire(self, state: int, pid: int) -> int:
        """The state after pattern ``pid`` fires: it becomes the step, the old step the previous."""
        prev = self.at_to_prev.get(state & self.at_all, 0)
        return (state & ~(self.at_all | self.prev_all)) | self.fire_mask[pid] | prev

    def situations(self, steps: Iterable[tuple[str, str | int]]) -> Iterator[tuple[int, int]]:
        """Each act of a parse graph's ``steps`` as ``(pattern, state before it)``, the visible
        input's bits in that state (``NONE``'s when no input came since the last act)."""
        state, vis = self.initial, 0
        none_bit = self.bit[NONE]
        for kind, value in steps:
            if kind == "input":
                vis, heard = self.input_masks(str(value))
                state |= heard
                continue
            pid = int(value)
            yield pid, state | (vis if vis else none_bit)
            state, vis = self.fire(state, pid), 0

    def waits(self, steps: Sequence[tuple[str, str | int]],
              waits: Collection[int]) -> Iterator[int]:
        """The state (``NONE`` visible) at each point of ``steps`` where the system waited
        (``ParseGraph.waits``: the index of the step after the wait)."""
        state, none_bit = self.initial, self.bit[NONE]
        for i, (kind, value) in enumerate(steps):
            if i in waits:
                yield state | none_bit
            if kind == "input":
                state |= self.input_masks(str(value))[1]
            else:
                state = self.fire(state, int(value))
        if len(steps) in waits:
            yield state | none_bit

    def mask(self, keys: frozenset[str]) -> int:
        return sum(self.bit[k] for k in keys)

    def input_masks(self, label: str) -> tuple[int, int]:
        """(visible-input bits, heard bits) for an input label unseen or seen in training;
        ``SURE`` when the graph has a ``sure`` level and the label's confidence reaches it."""
        sure = self.bit[SURE] if self.sure is not None and confidence(label) >= self.sure else 0
        if label in self.in_mask:
            return self.in_mask[label] | sure, self.heard_mask[label]
        ps = [p for p in self.prefixes if matches_prefix(label, p)]
        vis = self.bit[ANY] | self.bit[USER] | sum(self.bit[f"inp:{p}"] for p in ps)
        return vis | sure, sum(self.bit[f"heardp:{p}"] for p in ps)


def run(
    compiled: Compiled, rules: Sequence[tuple[int, int, int]], inputs: Sequence[str]
) -> list[int]:
    """Free run: the patterns fired at the start and after each input, in order.
    ``rules`` are ``(pattern, must_mask, mustnot_mask)``."""
    return [pid for group in run_groups(compiled, rules, inputs) for pid in group]


def run_groups(
    compiled: Compiled, rules: Sequence[tuple[int, int, int]], inputs: Sequence[str]
) -> list[list[int]]:
    """The patterns fired at the start (group 0) and after each input (group k)."""
    groups: list[list[int]] = []
    state, burst = compiled.initial, 0
    for label in [None, *inputs]:
        fired, state, burst = run_segment(compiled, rules, state, burst, label)
        groups.append(fired)
    return groups


Chooser = Callable[[list[int], int | None, Sequence[int]], int | None]


def run_segment(
    compiled: Compiled,
    rules: Sequence[tuple[int, int, int]],
    state: int,
    burst: int,
    label: str | None,
    choose: Chooser | None = None,
) -> tuple[list[int], int, int]:
    """One start (``label`` None) or input: the patterns fired, the new state and burst.
    ``choose(eligible branch indexes, default, patterns fired so far)`` may override a pass's
    greedy choice, as ``Session(fork_chooser=...)`` does on the emitted document, whose last
    branch (index ``len(rules)``, always eligible) waits."""
    none_bit = compiled.bit[NONE]
    fired: list[int] = []
    vis = 0
    sensed = False  # did the input's first pass make progress (DMPL §4.2)?
    if label is not None:
        vis, heard = compiled.input_masks(label)
        sensed = True  # the input counter always changes: a second pass follows
        state |= heard
        burst = 0
    first = True
    while burst < MAX_BURST:
        s = state | (vis if vis else none_bit)
        vis = 0
        pick: int | None = None
        if choose is None:
            for k, (_pid, must, mustnot) in enumerate(rules):
                if s & must == must and not s & mustnot:
                    pick = k
                    break
        else:
            eligible = [k for k, (_p, must, mustnot) in enumerate(rules)
                        if s & must == must and not s & mustnot]
            eligible.append(len(rules))  # the last branch waits: it changes nothing
            pick = choose(eligible, eligible[0], fired)
        if pick is not None and pick < len(rules) and rules[pick][0] != WAIT:
            pid = rules[pick][0]
            fired.append(pid)
            state = compiled.fire(state, pid)
            burst += 1
        elif not (first and sensed):
            break  # a pass without progress: the session is idle
        first = False
    return fired, state, burst
