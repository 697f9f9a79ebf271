"""Replaying a synthesized program with its own executor (no interpreter needed):
the same procedure as ``replay.PolicyReplayer``, used to measure during search and to
check that the emitted document behaves like the program it was made from."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from dmpl_core.synthesis._model import Compiled, Rule, run_groups
from dmpl_core.synthesis.andor import ANY_INPUT, AndOrGraph
from dmpl_core.synthesis.evaluate import Prediction
from dmpl_core.synthesis.replay import teacher_force
from dmpl_core.synthesis.transcripts import Transcript, Turn


class ModelReplayer:
    """A learned rule list over its And-Or graph, with an NLU for unlabelled user text."""

    def __init__(self, graph: AndOrGraph, rules: Sequence[Rule], nlu: Any = None) -> None:
        self.graph = graph
        self.c = Compiled(graph)
        self.rules = [(r.pattern, self.c.mask(r.must), self.c.mask(r.mustnot)) for r in rules]
        self.nlu = nlu

    def _label(self, turn: Turn) -> str:
        if turn.intent and turn.intent != "custom":
            return turn.intent
        if self.nlu is not None and turn.text:
            intent, _ = self.nlu.classify(turn.text)
            if intent:
                return str(intent)
        return ANY_INPUT

    def _groups(self, t: Transcript) -> list[list[str | None]]:
        labels = [self._label(x) for x in t.turns if x.speaker != "system"]
        pats = self.graph.patterns
        return [[a for pid in g for a in pats[pid].acts] for g in run_groups(self.c, self.rules, labels)]

    def free_run(self, t: Transcript) -> list[str | None]:
        return [a for g in self._groups(t) for a in g]

    def teacher_forced(self, t: Transcript) -> list[Prediction]:
        groups = iter(self._groups(t))
        first = next(groups)
        return teacher_force(t, first, lambda _turn: next(groups, []))
