"""Replaying a DMPL policy against transcripts through the public Session API.

Teacher forcing (documented in docs/synthesis.md): user and event turns are fed as
inputs; after each input the acts the session emitted are the *pending* stream.
An observed labelled system turn is predicted by the next pending act (none left:
``None``). The session then continues as if it had produced the observed act: when
that act is still ahead in the pending stream the acts before it are skipped (the
policy said more than the transcript), otherwise one pending act is consumed as a
substitution. Unlabelled system turns neither score nor move the stream.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from dmpl_core.synthesis.evaluate import Prediction
from dmpl_core.synthesis.transcripts import Transcript, Turn


def intent_of(payload: Any) -> str | None:
    """An act's intent: ``payload["intent"]`` of an object, else a string payload."""
    if isinstance(payload, dict):
        value = payload.get("intent")
        return value if isinstance(value, str) else None
    return payload if isinstance(payload, str) else None


def _acts(turn: Any) -> list[str | None]:
    return [intent_of(e.get("payload")) for e in turn.events if e.get("type") == "act"]


def _input_kwargs(turn: Turn) -> dict[str, Any]:
    kw: dict[str, Any] = {}
    if turn.text is not None:
        kw["text"] = turn.text
    if turn.intent is not None and turn.intent != "custom":
        kw["intent"] = turn.intent
    return kw


def teacher_force(
    t: Transcript, first: list[str | None], feed: Callable[[Turn], list[str | None]]
) -> list[Prediction]:
    """The procedure above, given the acts of the start and a function that feeds one
    input turn and returns the acts it produced."""
    pending, k = first, 0
    out: list[Prediction] = []
    for i, turn in enumerate(t.turns):
        if turn.speaker != "system":
            pending, k = feed(turn), 0
            continue
        if not (turn.labelled and turn.intent):
            continue
        actual = turn.intent
        out.append((i, pending[k] if k < len(pending) else None, actual))
        if actual in pending[k:]:
            k = pending.index(actual, k) + 1
        elif k < len(pending):
            k += 1
    return out


class PolicyReplayer:
    """A DMPL program replayed with a fresh seeded session per transcript."""

    def __init__(self, program: Any, seed: int = 0, limits: Any = None) -> None:
        self.program = program
        self.seed = seed
        self.limits = limits

    def _session(self) -> Any:
        from dmpl_core import Session  # the interpreter; imported late on purpose

        if self.limits is None:
            return Session(self.program, seed=self.seed)
        return Session(self.program, seed=self.seed, limits=self.limits)

    @staticmethod
    def _feed(session: Any, turn: Turn) -> list[str | None]:
        if session.status == "ended":
            return []
        return _acts(session.input(**_input_kwargs(turn)))

    def teacher_forced(self, t: Transcript) -> list[Prediction]:
        session = self._session()
        return teacher_force(t, _acts(session.start()), lambda turn: self._feed(session, turn))

    def free_run(self, t: Transcript) -> list[str | None]:
        session = self._session()
        emitted = _acts(session.start())
        for turn in t.turns:
            if turn.speaker != "system":
                emitted.extend(self._feed(session, turn))
        return emitted
