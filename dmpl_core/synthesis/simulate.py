"""Simulated users talking to a policy: realistic transcript sets of any size.

A simulated user is cooperative but noisy. At each of its turns it probes, on copies of
the session (``to_state`` / ``from_state``), a few of the intents the policy knows, and
calls an intent *understood* when the policy answers it differently from an input it
cannot know. It then says, by chance:

- an understood intent it has not said yet (it makes progress), most of the time;
- with ``skip``: an intent the policy does not expect now (the user skips the slot asked
  for, and the policy has to repair);
- with ``change``: a different value for something it already said (a sibling intent:
  ``statement.cake.layer`` after ``statement.cake.sponge``), a change of mind.

The words are one of the intent's own examples (the document's ``intents``; a policy
learned from transcripts holds the transcripts' real user turns there), so the text is a
paraphrase of the label. After a system act whose intent names a query (``query``, as in
the STAR convention of docs/synthesis.md) the backend answers with an event the policy
listens for (``query_success`` three times out of four when both exist). The user hangs
up when the policy ends the session or says goodbye (an act whose intent holds ``bye``), and
when the policy has said the same thing ``patience`` times in a row with no user turn between
(a loop: the user gets nothing new and gives up). The reason is
the transcript's ``meta["end"]``.

Each conversation has its own generator seeded from ``(seed, index)``: the set is
deterministic per seed, and conversation *i* does not depend on how many come before it
(so sets can be produced in parallel or resumed).
"""

from __future__ import annotations

import json
import random
import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from dmpl_core.synthesis.forcing import intent_of
from dmpl_core.synthesis.transcripts import Transcript, Turn

__all__ = ["Noise", "input_names", "simulate", "simulate_one"]

_NONSENSE = "__simulated.unknown__"
_CLOSING = re.compile(r"(good)?bye", re.IGNORECASE)


@dataclass(frozen=True)
class Noise:
    """How the simulated users stray from the happy path."""

    skip: float = 0.15
    """Chance a user turn says something the policy does not expect now."""
    change: float = 0.1
    """Chance a user turn changes an earlier answer (a sibling intent)."""
    labelled: bool = False
    """Keep the intent on user turns (a real log has only the words: off by default)."""
    max_turns: int = 14
    """User and event turns per conversation at most."""
    probes: int = 6
    """Intents probed per user turn (the cost of a turn grows with it)."""
    success: float = 0.75
    """Chance a query's event is its success when both outcomes are known."""
    patience: int = 3
    """The user hangs up once the policy has said the same act (intent and words) this many
    times in a row without the user getting a word in (a loop). A question asked again after
    the user's answer is a repair, not a loop: the user answers on. 0: never."""


def input_names(document: Any) -> set[str]:
    """Every intent a condition of the document tests (``["input", "`name`"]``)."""
    found: set[str] = set()
    stack = [document]
    while stack:
        node = stack.pop()
        if isinstance(node, dict):
            stack.extend(node.values())
        elif isinstance(node, list):
            if (len(node) >= 2 and node[0] == "input" and isinstance(node[1], str)
                    and node[1].startswith("`") and node[1].endswith("`")):
                found.add(node[1][1:-1])
            stack.extend(node)
    return found


def _sibling(intent: str, said: list[str], known: list[str], rng: random.Random) -> str | None:
    """Another value for something already said: an intent sharing its parent label."""
    for old in rng.sample(said, len(said)):
        parent = old.rsplit(".", 1)[0]
        options = [k for k in known if k != old and k.rsplit(".", 1)[0] == parent]
        if options:
            return rng.choice(options)
    return None


class _Probe:
    """What the policy does with one input, tried on a copy of the session."""

    def __init__(self, program: Any, state: dict[str, Any]) -> None:
        self.program, self.state = program, state
        self.baseline = self._signature(_NONSENSE)

    def _signature(self, intent: str) -> str:
        from dmpl_core import Session  # the interpreter; imported late on purpose

        s = Session.from_state(self.program, self.state)
        out = s.input(intent=intent)
        acts = [e.get("payload") for e in out.events if e.get("type") == "act"]
        return json.dumps([acts, s.status, s.variables], sort_keys=True, default=str)

    def understood(self, intent: str) -> bool:
        return self._signature(intent) != self.baseline


def _system_turns(events: list[dict[str, Any]]) -> list[Turn]:
    out = []
    for e in events:
        if e.get("type") != "act":
            continue
        payload = e.get("payload")
        text = payload.get("text") if isinstance(payload, dict) else payload
        out.append(Turn("system", intent_of(payload), text if isinstance(text, str) else None))
    return [t for t in out if t.intent is not None or t.text is not None]


def _repeated(turns: list[Turn]) -> int:
    """How many times in a row the policy has said its last act with no user turn between
    (a backend event does not break the run: the user still has not had a word in)."""
    run, last = 0, None
    for t in reversed(turns):
        if t.speaker == "user":
            break
        if t.speaker != "system":
            continue
        if last is None:
            last = (t.intent, t.text)
        elif (t.intent, t.text) != last:
            break
        run += 1
    return run


def simulate_one(program: Any, index: int, seed: int = 0, noise: Noise | None = None,
                 prefix: str = "sim") -> Transcript:
    """Conversation ``index`` of the set ``seed``: a transcript in the project's format."""
    from dmpl_core import Session

    noise = noise or Noise()
    rng = random.Random(f"{seed}:{index}")
    examples = {k: list(v) for k, v in sorted(program.intents.items()) if v}
    spoken = list(examples)
    heard = sorted(input_names(program.document) - set(examples))
    events = [e for e in heard if e.startswith("query")] or heard
    session = Session(program, seed=rng.randrange(2**31))
    turns = _system_turns(session.start().events)
    said: list[str] = []
    users = 0
    end = "turns"  # why the conversation ended (the transcript's meta["end"])
    while True:
        if session.status == "ended":
            end = "policy"
            break
        if noise.patience and _repeated(turns) >= noise.patience:
            end = "repeated"  # the policy loops: the user hangs up
            break
        if users >= noise.max_turns or not (spoken or events):
            break
        users += 1
        last = next((t.intent for t in reversed(turns) if t.speaker == "system"), None)
        if users > 1 and last is not None and _CLOSING.search(last):
            end = "goodbye"  # the policy said goodbye: the user hangs up (learned policies never pop)
            break
        probe = _Probe(program, session.to_state())
        if events and last is not None and "query" in last:
            ok = [e for e in events if probe.understood(e)]
            if ok:
                win = [e for e in ok if e.endswith("success")]
                pick = rng.choice(win if win and rng.random() < noise.success else ok)
                turns.append(Turn("event", pick, None))
                turns.extend(_system_turns(session.input(intent=pick).events))
                continue
        intent = _choose(probe, spoken, said, rng, noise) if spoken else None
        if intent is None:
            end = "stuck"  # nothing the user could say moves the policy: the user hangs up
            break
        said.append(intent)
        text = rng.choice(examples[intent])
        turns.append(Turn("user", intent if noise.labelled else None, text))
        # the policy hears the words, as it would from a real user, and reads them itself
        turns.extend(_system_turns(session.input(text=text).events))
    meta = {"source": "simulated", "seed": seed, "index": index, "end": end}
    return Transcript(f"{prefix}-{seed}-{index:06d}", tuple(turns), meta, "")


def _choose(probe: _Probe, spoken: list[str], said: list[str], rng: random.Random,
            noise: Noise) -> str | None:
    roll = rng.random()
    if roll < noise.change and said:
        other = _sibling(said[-1], said, spoken, rng)
        if other is not None:
            return other
    # what a user has not answered yet: another value of something said is a change of
    # mind, which ``change`` decides, not progress
    parents = {k.rsplit(".", 1)[0] for k in said}
    fresh = [k for k in spoken if k not in said and k.rsplit(".", 1)[0] not in parents]
    # a user says goodbye (an intent holding ``bye``) only when nothing else moves the policy
    opening = [k for k in fresh if not _CLOSING.search(k)]
    closing = [k for k in fresh if _CLOSING.search(k)]
    order = rng.sample(opening, len(opening)) + rng.sample(said, len(said))
    tried = order[: noise.probes] + closing
    if roll > 1.0 - noise.skip:
        for k in tried:
            if not probe.understood(k):
                return k
    for k in tried:
        if probe.understood(k):
            return k
    return None


def simulate(program: Any, conversations: int, seed: int = 0, noise: Noise | None = None,
             start: int = 0) -> Iterator[Transcript]:
    """Conversations ``start .. start + conversations - 1`` of the set ``seed``, one at a time
    (a generator: nothing is kept, so sets of any size stream to disk)."""
    for i in range(start, start + conversations):
        yield simulate_one(program, i, seed, noise)
