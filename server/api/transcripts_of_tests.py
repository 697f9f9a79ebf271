"""A policy's saved tests as transcripts (docs/transcripts.md, the JSON form).

The mapping is the inverse of how ``dmpl_core.synthesis`` reads a conversation
(docs/synthesis.md, "Metrics"), so that evaluating the policy on the file replays each test:

- an act is a ``system`` turn. Its intent is ``payload["intent"]`` when the payload is an
  object with a string one, else the payload itself when it is a string; its text is
  ``payload["text"]`` when that is a string, else the string payload. An act with neither
  (a number, a list, an object with no string ``intent`` or ``text``) is an unlabelled turn
  (``intent: null``) whose text is the payload's JSON, so that no act is lost and the
  teacher forcing reads it as the unlabelled act it is;
- an input is a ``user`` turn with the input's ``text`` and ``intent`` (each ``null`` when
  the input has none), which the evaluator sends back as the same ``input()``: an input with
  only an intent is a turn with only an intent, sent as ``input(intent=…)``, and one with only
  a text is an unlabelled turn, which the policy's NLU classifies again as it did live;
- an empty intent is no label (``null``, as the importer reads it). An act whose text is
  empty and that has no intent counts as one with neither (its text is its JSON, e.g.
  ``{"text": ""}``), because the studio's reader takes an empty text for none. An input is
  written as it came, so one of only an empty text keeps ``text: ""`` (the studio never
  sends one: it trims what is typed); one of only an empty intent becomes ``text: ""`` too,
  the nearest input a turn can say.

A test with no acts and no inputs has no turns and is left out: the format has no empty
transcript. Ids come from the test names (see ``transcript_id``).
"""

from __future__ import annotations

import json
import re
import unicodedata
from collections.abc import Iterable
from typing import Any

from dmpl_core.synthesis import intent_of
from dmpl_core.synthesis.transcripts import Transcript, Turn

MAX_ID = 80
SOURCE = "studio test"


def _string(value: Any) -> str | None:
    return value if isinstance(value, str) and value else None


def act_turn(payload: Any) -> Turn:
    """The system turn of one act payload."""
    intent = intent_of(payload) or None  # the evaluator's reading; an empty one is no label
    text = _string(payload.get("text") if isinstance(payload, dict) else payload)
    if intent is None and text is None:
        text = json.dumps(payload, ensure_ascii=False, sort_keys=True)
    return Turn("system", intent, text)


def input_turn(given: dict[str, Any]) -> Turn:
    """The user turn of one input as the session received it (``text``, ``intent`` or both)."""
    intent = _string(given.get("intent"))
    text = given.get("text") if isinstance(given.get("text"), str) else None
    return Turn("user", intent, "" if intent is None and text is None else text)


def transcript_id(name: str, taken: set[str]) -> str:
    """A safe, unique id from a test name: ASCII letters (lower case), digits, ``.``, ``_``
    and ``-``, other runs of characters as one ``-``, at most 80 characters, ``test`` when
    nothing is left; ``-2``, ``-3``, … when another test of the file has it already."""
    ascii_name = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode()
    base = re.sub(r"[^a-z0-9._-]+", "-", ascii_name.lower()).strip("-._")
    base = base[:MAX_ID].rstrip("-._") or "test"
    candidate, n = base, 2
    while candidate in taken:
        candidate, n = f"{base}-{n}", n + 1
    taken.add(candidate)
    return candidate


def turns_of(start: list[Any], steps: list[dict[str, Any]]) -> list[Turn]:
    """The start's acts, then each input and the acts that answered it, in order."""
    turns = [act_turn(p) for p in start]
    for step in steps:
        turns.append(input_turn(step["input"]))
        turns.extend(act_turn(p) for p in step["acts"])
    return turns


def transcripts_of(policy_id: int, policy_name: str,
                   tests: Iterable[tuple[int, str, int, dict[str, Any]]]) -> list[Transcript]:
    """One transcript per test ``(id, name, seed, conversation)`` that has a turn, in order."""
    taken: set[str] = set()
    out = []
    for test_id, name, seed, conversation in tests:
        turns = turns_of(conversation["start"], conversation["steps"])
        if not turns:
            continue
        meta = {"source": SOURCE, "policy_id": policy_id, "policy": policy_name,
                "test_id": test_id, "test": name, "seed": seed}
        out.append(Transcript(transcript_id(name, taken), tuple(turns), meta))
    return out
