"""Replaying a synthesized program with its own executor (no interpreter needed): the
same procedures as ``replay.PolicyReplayer``, used to measure during search and to check
that the emitted document behaves like the program it was made from."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from dmpl_core.synthesis._model import Compiled, Read, Rule, run_groups, run_segment
from dmpl_core.synthesis.andor import ANY_INPUT, AndOrGraph
from dmpl_core.synthesis.evaluate import Prediction
from dmpl_core.synthesis.forcing import MAX_RUNS, Call, Parse, Segment, force
from dmpl_core.synthesis.transcripts import Transcript, Turn


class ModelSegment:
    """One segment run by the executor; a fork decision is a pass's choice of rule, as
    in the emitted document (one greedy fork per pass)."""

    def __init__(self, rep: ModelReplayer, state: tuple[int, int, tuple[str, ...]] | None,
                 label: str | None):
        self.rep, self.label = rep, label
        self.state = state if state is not None else (rep.c.initial, 0, rep.slots0)
        self.slots = rep.heard(self.state[2], label)
        self.runs = 0
        self._cache: dict[tuple[int | None, ...], Parse] = {}

    def replay(self, script: tuple[int | None, ...]) -> Parse:
        hit = self._cache.get(script)
        if hit is not None:
            return hit
        pats = self.rep.graph.patterns
        calls: list[Call] = []

        def choose(eligible: list[int], default: int | None, fired: Sequence[int]) -> int | None:
            k = len(calls)
            pick = script[k] if k < len(script) else default
            if pick is not None and pick not in eligible:
                pick = default
            before = sum(len(pats[p].acts) for p in fired)
            calls.append(Call(tuple(eligible), default, pick, before))
            return pick

        fired, bits, burst = run_segment(self.rep.c, self.rep.rules, *self.state[:2],
                                         self.label, choose)
        acts = tuple(self.rep.fill(a, self.slots) for pid in fired for a in pats[pid].acts)
        overrides = sum(1 for c in calls if c.taken != c.default)
        parse = Parse(script, acts, tuple(calls), (bits, burst, self.slots), overrides)
        self.runs += 1
        self._cache[script] = parse
        return parse


class ModelReplayer:
    """A learned rule list over its And-Or graph, with an NLU for unlabelled user text."""

    def __init__(self, graph: AndOrGraph, rules: Sequence[Rule], nlu: Any = None,
                 max_runs: int = MAX_RUNS) -> None:
        self.graph = graph
        self.c = Compiled(graph)
        self.rules = [(r.pattern, self.c.mask(r.must), self.c.mask(r.mustnot)) for r in rules]
        self.nlu = nlu
        self.max_runs = max_runs
        self.scheme = graph.slots
        self.slots0 = self.scheme.initial() if self.scheme is not None else ()

    def heard(self, slots: tuple[str, ...], label: str | None) -> tuple[str, ...]:
        return slots if self.scheme is None else self.scheme.heard(slots, label)

    def fill(self, act: str, slots: tuple[str, ...]) -> str:
        return act if self.scheme is None else self.scheme.fill(act, slots)

    def _label(self, turn: Turn) -> str:
        if turn.intent and turn.intent != "custom":
            return turn.intent
        if self.nlu is not None and turn.text:
            intent, score = self.nlu.classify(turn.text)
            if intent:  # with the confidence the interpreter gives ``_confidence``
                return Read(str(intent), float(score))
        return ANY_INPUT

    def free_run(self, t: Transcript) -> list[str | None]:
        labels = [self._label(x) for x in t.turns if x.speaker != "system"]
        pats = self.graph.patterns
        out: list[str | None] = []
        slots = self.slots0
        for label, fired in zip([None, *labels], run_groups(self.c, self.rules, labels),
                                strict=True):
            slots = self.heard(slots, label)
            out.extend(self.fill(a, slots) for pid in fired for a in pats[pid].acts)
        return out

    def teacher_forced(self, t: Transcript) -> list[Prediction]:
        def open_segment(state: Any, turn: Turn | None) -> Segment:
            return ModelSegment(self, state, None if turn is None else self._label(turn))

        return force(t, open_segment, self.max_runs)
