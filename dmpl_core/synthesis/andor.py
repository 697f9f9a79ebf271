"""Parse graphs (one linear graph per transcript and topic) merged into an And-Or graph.

A system run (consecutive labelled system turns) is cut into action patterns of at
most three atomic acts (AND nodes); every user or event turn is an OR selection
labelled by its intent. Unlabelled user turns get a pseudo-intent named after the
system act that answered them (``user.<act>``) when ``pseudo_intents`` is on, so that
the policy's NLU can learn which utterances lead where; otherwise they stay unlabelled.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from dmpl_core.synthesis.transcripts import Transcript, Turn

if TYPE_CHECKING:  # _slots reads the executor's token test, which imports this module
    from dmpl_core.synthesis._slots import SlotScheme

MAX_PATTERN = 3
ANY_INPUT = "*"  # the OR label of an input without intent


@dataclass(frozen=True)
class Pattern:
    """An AND node: up to three acts always performed together."""

    acts: tuple[str, ...]
    texts: tuple[str | None, ...]
    topic: str


@dataclass
class ParseGraph:
    """One transcript (or one topic of it) as a linear sequence of OR selections
    (inputs) and AND nodes (patterns, by index into the graph's patterns)."""

    transcript: str
    steps: list[tuple[str, str | int]] = field(default_factory=list)  # ("input", label)|("act", i)
    # indexes of act steps that follow an unlabelled system turn (said since the last act):
    # what came before that turn is not their context
    after_gap: set[int] = field(default_factory=set)
    # where the system waited: indexes of the steps (an input; ``len(steps)``: the end) that
    # came right after the start or an act with no system turn between. Waiting is an outcome
    # of "what does the bot do next, with no new input" as much as an act is
    waits: set[int] = field(default_factory=set)
    # how many transcripts take this path: a log read as a stream keeps one graph per
    # distinct path (``_log``), with the ids of its transcripts and their positions in the
    # log (empty: the graphs are the log's transcripts, one each, in order)
    count: int = 1
    ids: list[str] = field(default_factory=list)
    members: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.ids:
            self.ids = [self.transcript]


@dataclass
class AndOrGraph:
    """Parse graphs glued by their shared patterns and input labels."""

    patterns: list[Pattern]
    graphs: list[ParseGraph]
    examples: dict[str, list[str]]  # input label -> user utterances
    edges: Counter[tuple[int | None, str | None, int]]  # (previous pattern, input, pattern)
    events: set[str] = field(default_factory=set)  # the labels of event turns
    # labels the policy's NLU can give that no input step has (the pseudo-intents that the
    # leave-one-out guesses never produced), so that the executor can test them
    nlu_labels: list[str] = field(default_factory=list)
    # the confidence at which a reading is trusted by the confident-reading rules (``SURE``;
    # docs/synthesis.md); None: the program has none
    sure: float | None = None
    # the order slots the acts' labels are templated with (``_slots``); None: whole labels
    slots: SlotScheme | None = None

    def labels(self) -> list[str]:
        """Every input label seen, in first-seen order, then the other ``nlu_labels``."""
        seen: dict[str, None] = {}
        for g in self.graphs:
            for kind, value in g.steps:
                if kind == "input" and isinstance(value, str):
                    seen.setdefault(value, None)
        for label in self.nlu_labels:
            seen.setdefault(label, None)
        return list(seen)


def _topic(turn: Turn, acts: Sequence[str]) -> str:
    if turn.topic:
        return turn.topic
    return acts[0].split(".")[0].split("_")[0] or "dialogue"


def pseudo_intent(turns: Sequence[Turn], i: int) -> str | None:
    """The label synthesis gives the unlabelled user turn ``i``: ``user.<next act>``, the
    system's next labelled act before the user speaks again (``None`` when there is none)."""
    for nxt in turns[i + 1 :]:
        if nxt.speaker != "system":
            return None
        if nxt.labelled and nxt.intent:
            return f"user.{nxt.intent}"
    return None


def turn_label(turns: Sequence[Turn], i: int, pseudo: bool) -> str:
    """The input label of turn ``i`` in a parse graph."""
    turn = turns[i]
    if turn.intent and turn.intent != "custom":
        return turn.intent
    if turn.speaker == "user" and pseudo:
        return pseudo_intent(turns, i) or ANY_INPUT
    return ANY_INPUT


def _runs(t: Transcript, pseudo: bool) -> list[tuple[str, object]]:
    """The transcript as inputs and system runs (lists of labelled turns)."""
    out: list[tuple[str, object]] = []
    run: list[Turn] = []
    for i, turn in enumerate(t.turns):
        if turn.speaker == "system":
            if turn.labelled:
                run.append(turn)
            else:
                if run:
                    out.append(("run", run))
                    run = []
                out.append(("gap", None))
            continue
        if run:
            out.append(("run", run))
            run = []
        out.append(("input", turn_label(t.turns, i, pseudo)))
    if run:
        out.append(("run", run))
    return out


def _chunks(run: Sequence[Turn]) -> list[Sequence[Turn]]:
    # balanced cuts (5 -> 3+2, 4 -> 2+2) keep patterns comparable across transcripts
    n = len(run)
    parts = -(-n // MAX_PATTERN)
    size, extra = divmod(n, parts)
    out, start = [], 0
    for k in range(parts):
        end = start + size + (1 if k < extra else 0)
        out.append(run[start:end])
        start = end
    return out


class GraphBuilder:
    """``build_graph`` one transcript at a time, for a log read as a stream: ``parse`` adds a
    transcript's patterns, examples, edges and events to the graph being built and
    returns its parse graph, which the caller keeps or merges (``AndOrGraph.graphs`` may
    hold one graph per distinct path, with its ``count``)."""

    def __init__(self, pseudo_intents: bool = True) -> None:
        self.pseudo_intents = pseudo_intents
        self._index: dict[tuple[str, ...], int] = {}
        self.patterns: list[Pattern] = []
        self.examples: dict[str, list[str]] = defaultdict(list)
        # membership checks in a set: the lists keep first-seen order, but scanning them
        # made a log of thousands quadratic
        self._known_texts: dict[str, set[str]] = defaultdict(set)
        self.edges: Counter[tuple[int | None, str | None, int]] = Counter()
        self.events: dict[str, None] = {}

    def parse(self, t: Transcript, record: bool = True) -> ParseGraph:
        """``t``'s parse graph; with ``record`` off it only reads (every pattern of ``t`` must
        be known already: a transcript parsed before)."""
        pseudo = self.pseudo_intents
        if record:
            for i, turn in enumerate(t.turns):
                if turn.speaker == "user" and turn.text:
                    label = turn_label(t.turns, i, pseudo)
                    if label != ANY_INPUT and turn.text not in self._known_texts[label]:
                        self._known_texts[label].add(turn.text)
                        self.examples[label].append(turn.text)
                elif turn.speaker == "event" and turn.intent:
                    self.events.setdefault(turn.intent, None)
        g = ParseGraph(t.id)
        prev: int | None = None
        pending_input: str | None = None
        gap = False
        could_act = True  # at the start or right after an act: the system may act unprompted
        for kind, value in _runs(t, pseudo):
            if kind == "gap":
                gap = True
                continue
            if kind == "input":
                assert isinstance(value, str)
                if could_act and not gap:
                    g.waits.add(len(g.steps))
                could_act = False
                g.steps.append(("input", value))
                pending_input = value
                continue
            assert isinstance(value, list)
            for chunk in _chunks(value):
                acts = tuple(x.intent or "" for x in chunk)
                if record:
                    pid = self._pattern(acts, chunk, prev, pending_input)
                else:
                    pid = self._index[acts]
                if gap:
                    g.after_gap.add(len(g.steps))
                    gap = False
                g.steps.append(("act", pid))
                prev, pending_input = pid, None
                could_act = True
        if g.steps and could_act and not gap:
            g.waits.add(len(g.steps))  # the conversation ended with the system silent
        return g

    def _pattern(self, acts: tuple[str, ...], chunk: Sequence[Turn], prev: int | None,
                 pending_input: str | None) -> int:
        if acts not in self._index:
            self._index[acts] = len(self.patterns)
            self.patterns.append(Pattern(acts, tuple(x.text for x in chunk),
                                         _topic(chunk[0], acts)))
        pid = self._index[acts]
        self.edges[(prev, pending_input, pid)] += 1
        return pid

    def graph(self, graphs: list[ParseGraph]) -> AndOrGraph:
        """The And-Or graph of everything parsed, with ``graphs`` as its parse graphs."""
        return AndOrGraph(self.patterns, graphs, dict(self.examples), self.edges,
                          set(self.events))


def build_graph(transcripts: Sequence[Transcript], pseudo_intents: bool = True) -> AndOrGraph:
    """Parse every transcript and merge the parse graphs (one per transcript)."""
    builder = GraphBuilder(pseudo_intents)
    return builder.graph([builder.parse(t) for t in transcripts])
