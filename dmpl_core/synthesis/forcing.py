"""Exact teacher forcing of any DMPL policy: a bounded parser over fork choices.

A transcript is cut into *segments*: the session's start, or one user/event input, followed
by the run of system turns up to the next input. Each segment is one ``start()`` or
``input()`` of a session restored from the state the previous segment left. At the k-th
real fork decision of the segment the chooser plays ``script[k]`` (past the script's end:
the scheme's own choice), so a script is a parse of the segment. At the j-th labelled
system turn of the run the policy's prediction is act j of the current parse; when it is
not the observed act, the search looks for a script whose acts reproduce the run so far
plus that act; failing that the policy's own act stands in for the observed one (or, when
it said nothing, nothing is consumed). An unlabelled system turn is not scored; a parse
whose act at its position is unlabelled (a payload without intent) is preferred, and failing
that the policy's act there, if any, stands for it. At the end of the run a parse that stops
there is preferred. The full procedure is in docs/synthesis.md ("Teacher forcing, exactly").
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from dmpl_core.synthesis.evaluate import Prediction
from dmpl_core.synthesis.transcripts import Transcript, Turn

WILD = object()  # a pattern position the policy fills with whatever act it chooses
UNLABELLED = None  # a pattern position an unlabelled act fills (an act without intent)
MAX_RUNS = 48  # turn replays per search: bounds the parser on policies with many forks


def intent_of(payload: Any) -> str | None:
    """An act's intent: ``payload["intent"]`` of an object, else a string payload."""
    if isinstance(payload, dict):
        value = payload.get("intent")
        return value if isinstance(value, str) else None
    return payload if isinstance(payload, str) else None


def input_kwargs(turn: Turn) -> dict[str, Any]:
    """A user or event turn as ``Session.input`` arguments (an unlabelled turn: text only)."""
    kw: dict[str, Any] = {}
    if turn.text is not None:
        kw["text"] = turn.text
    if turn.labelled:
        kw["intent"] = turn.intent
    if not kw:
        kw["intent"] = turn.intent  # ``custom`` without text: the label is all there is
    return kw


@dataclass(frozen=True)
class Call:
    """One real fork decision: the eligible branches, the scheme's choice, the branch
    taken, and how many acts the segment had emitted before it."""

    eligible: tuple[int, ...]
    default: int | None
    taken: int | None
    acts_before: int


@dataclass(frozen=True)
class Parse:
    """One replay of a segment under a script."""

    script: tuple[int | None, ...]
    acts: tuple[str | None, ...]
    calls: tuple[Call, ...]
    state: Any  # what the next segment starts from
    overrides: int


class Segment(Protocol):
    """One segment of a transcript, replayable under any script of fork choices."""

    runs: int  # replays done so far (cached ones not counted)

    def replay(self, script: tuple[int | None, ...]) -> Parse: ...


Opener = Callable[[Any, Turn | None], Segment]  # (state or None at the start, input turn)


def _mismatch(parse: Parse, pattern: Sequence[object], exact: bool) -> int | None:
    """The first act position that breaks ``pattern`` (None: the parse fits)."""
    for p, want in enumerate(pattern):
        if p >= len(parse.acts):
            return p
        if want is not WILD and parse.acts[p] != want:
            return p
    if exact and len(parse.acts) > len(pattern):
        return len(pattern)
    return None


def search(
    seg: Segment,
    pattern: Sequence[object],
    start: Sequence[tuple[int | None, ...]] = ((),),
    exact: bool = False,
    max_runs: int = MAX_RUNS,
) -> Parse | None:
    """The parse with the fewest overridden forks (then the latest one) whose acts begin
    with ``pattern`` (``exact``: are ``pattern``), found within ``max_runs`` replays."""
    tie = itertools.count()
    queue: list[tuple[int, int, int, tuple[int | None, ...]]] = []
    for s in start:
        heapq.heappush(queue, (0, 0, next(tie), s))
    seen: set[tuple[int | None, ...]] = set()
    budget = seg.runs + max_runs
    while queue and seg.runs < budget:
        _, _, _, script = heapq.heappop(queue)
        if script in seen:
            continue
        seen.add(script)
        parse = seg.replay(script)
        m = _mismatch(parse, pattern, exact)
        if m is None:
            return parse
        taken = tuple(c.taken for c in parse.calls)
        # only a decision made before act m was emitted can change act m
        for i in range(len(script), len(parse.calls)):
            call = parse.calls[i]
            if call.acts_before > m:
                break
            for b in call.eligible:
                if b != call.taken:
                    heapq.heappush(queue, (parse.overrides + 1, -i, next(tie), (*taken[:i], b)))
    return None


def _segments(t: Transcript) -> list[tuple[Turn | None, list[tuple[int, Turn]]]]:
    out: list[tuple[Turn | None, list[tuple[int, Turn]]]] = [(None, [])]
    for i, turn in enumerate(t.turns):
        if turn.speaker == "system":
            out[-1][1].append((i, turn))
        else:
            out.append((turn, []))
    return out


def force(t: Transcript, open_segment: Opener, max_runs: int = MAX_RUNS) -> list[Prediction]:
    """Teacher forcing (the procedure of the module docstring): every labelled system
    turn's (index, predicted intent, observed intent)."""
    out: list[Prediction] = []
    state: Any = None
    for call, run in _segments(t):
        seg = open_segment(state, call)
        cur = seg.replay(())
        pattern: list[object] = []
        for i, turn in run:
            j = len(pattern)
            if not (turn.labelled and turn.intent):
                # the system said something unlabelled: not scored. The closest parse says
                # an unlabelled act there; failing that, the policy's act there stands for it
                if j < len(cur.acts) and cur.acts[j] is UNLABELLED:
                    pattern.append(UNLABELLED)
                    continue
                found = search(seg, [*pattern, UNLABELLED], (cur.script, ()), max_runs=max_runs)
                if found is not None:
                    cur = found
                    pattern.append(UNLABELLED)
                elif j < len(cur.acts):
                    pattern.append(WILD)
                continue
            predicted = cur.acts[j] if j < len(cur.acts) else None
            out.append((i, predicted, turn.intent))
            if j < len(cur.acts) and predicted == turn.intent:
                pattern.append(turn.intent)
                continue
            found = search(seg, [*pattern, turn.intent], (cur.script, ()), max_runs=max_runs)
            if found is not None:
                cur = found
                pattern.append(turn.intent)
            elif j < len(cur.acts):
                pattern.append(WILD)  # the policy's own act stands in for the observed one
        if len(cur.acts) > len(pattern):
            # the next input shows that the system stopped here: prefer a parse that does
            found = search(seg, pattern, (cur.script,), exact=True, max_runs=max_runs)
            cur = found if found is not None else cur
        state = cur.state
    return out
