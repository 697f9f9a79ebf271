"""Replaying any DMPL policy against transcripts through the public Session API.

Teacher forcing is ``forcing.force`` (docs/synthesis.md, "Teacher forcing"): each segment
of a transcript is one ``start()`` or ``input()`` of a session restored from the state the
previous segment left (``to_state`` / ``from_state``), and a ``fork_chooser`` plays the
parser's script of fork choices. The free run feeds the inputs to one session.
"""

from __future__ import annotations

from typing import Any

from dmpl_core.synthesis.evaluate import Prediction
from dmpl_core.synthesis.forcing import (
    MAX_RUNS,
    Call,
    Parse,
    Segment,
    force,
    input_kwargs,
    intent_of,
)
from dmpl_core.synthesis.transcripts import Transcript, Turn

__all__ = ["PolicyReplayer", "SessionSegment", "intent_of"]


class SessionSegment:
    """A segment run by the interpreter from a saved session state (``to_state``)."""

    def __init__(
        self, program: Any, seed: int, limits: Any, nlu: Any, state: dict[str, Any] | None,
        turn: Turn | None,
    ) -> None:
        self.program, self.seed, self.limits, self.nlu = program, seed, limits, nlu
        self.state, self.turn = state, turn
        self.runs = 0
        self._cache: dict[tuple[int | None, ...], Parse] = {}

    def replay(self, script: tuple[int | None, ...]) -> Parse:
        """The segment's acts and fork decisions when the first forks follow ``script``."""
        hit = self._cache.get(script)
        if hit is not None:
            return hit
        from dmpl_core import Session  # the interpreter; imported late on purpose

        calls: list[Call] = []
        holder: list[Any] = []

        def chooser(_pointer: str, eligible: list[int], chosen: int | None) -> int | None:
            k = len(calls)
            pick = script[k] if k < len(script) else chosen
            if pick is not None and pick not in eligible:
                pick = chosen  # cannot happen on a deterministic replay; stay safe
            # act_seq is the §9.2 state's act counter: it orders decisions among the acts
            before = holder[0].act_seq - start_seq
            calls.append(Call(tuple(eligible), chosen, pick, before))
            return pick

        if self.state is None:
            session = Session(self.program, seed=self.seed, limits=self.limits, nlu=self.nlu,
                              fork_chooser=chooser)
        else:
            session = Session.from_state(self.program, self.state, limits=self.limits,
                                         nlu=self.nlu, fork_chooser=chooser)
        holder.append(session)
        start_seq = session.act_seq
        if self.turn is None:
            out = session.start()
        elif session.status == "ended":
            out = None
        else:
            out = session.input(**input_kwargs(self.turn))
        acts = () if out is None else tuple(
            intent_of(e.get("payload")) for e in out.events if e.get("type") == "act")
        overrides = sum(1 for c in calls if c.taken != c.default)
        parse = Parse(script, acts, tuple(calls), session.to_state(), overrides)
        self.runs += 1
        self._cache[script] = parse
        return parse




class PolicyReplayer:
    """Any DMPL program replayed against transcripts, with fresh seeded sessions."""

    def __init__(self, program: Any, seed: int = 0, limits: Any = None, nlu: Any = None,
                 max_runs: int = MAX_RUNS) -> None:
        self.program, self.seed, self.limits, self.nlu = program, seed, limits, nlu
        self.max_runs = max_runs

    def teacher_forced(self, t: Transcript) -> list[Prediction]:
        """Every labelled system turn's (index, predicted intent, observed intent)."""
        def open_segment(state: Any, turn: Turn | None) -> Segment:
            return SessionSegment(self.program, self.seed, self.limits, self.nlu, state, turn)

        return force(t, open_segment, self.max_runs)

    def free_run(self, t: Transcript) -> list[str | None]:
        """The intents of the acts the policy emits when fed the transcript's inputs."""
        from dmpl_core import Session

        session = Session(self.program, seed=self.seed, limits=self.limits, nlu=self.nlu)
        turns = [session.start()]
        for turn in t.turns:
            if turn.speaker != "system" and session.status != "ended":
                turns.append(session.input(**input_kwargs(turn)))
        # an act without intent (free text) has nothing to collect
        intents = [intent_of(e.get("payload")) for x in turns for e in x.events
                   if e.get("type") == "act"]
        return [x for x in intents if x is not None]
