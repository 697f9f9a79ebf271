"""Warnings for writers (issue 9): what a content writer gets wrong without seeing it.

- ``empty_say``: a say step with nothing to say (the chat shows an empty bubble).
- ``input_not_intent``: ``["input", "`words`"]`` where the words are neither an intent of the
  document nor one of its examples, so only those exact words match and the NLU never helps.
  The suggestion is a JSON merge patch of the document (RFC 7386) that makes them an intent.
- ``condition_before_wait``: a step with both ``if`` and ``await`` whose condition reads the
  input. ``if`` is checked before the wait (§3.2), so it tests the previous input, not the
  answer. The suggestion is the step in the other order (wait first, then check), as JSON.

Runs only on documents without errors: their depth is bounded, so plain recursion is safe.
"""

from __future__ import annotations

import json
from typing import Any

from dmpl_core._validation_names import esc, is_literal
from dmpl_core._validation_walk import READS_INPUT
from dmpl_core.errors import Issue

_CONTAINERS = ("@do", "@fork")


def _normal(s: str) -> str:
    """§7.1's normalisation (the same as ``nlu.normalize_text``, without importing the NLU)."""
    return " ".join(s.split()).casefold()


def writer_warnings(doc: Any) -> list[Issue]:
    """Every writer warning of a valid document, in walk order."""
    out: list[Issue] = []
    if not isinstance(doc, dict):
        return out
    if "dmpl" in doc or "main" in doc:
        # Only a document that uses the NLU (it has intents) is told about exact words: one
        # without any (the W3C examples, the conformance cases) matches words by design.
        intents = doc.get("intents")
        w = _Walk(intents if isinstance(intents, dict) and intents else None, out)
        w.statement(doc.get("main"), "/main")
        comps = doc.get("components")
        if isinstance(comps, dict):
            for name, stmt in comps.items():
                w.statement(stmt, f"/components/{esc(str(name))}")
    else:
        # A bare statement (the W3C form) has no intents table: its input tests are exact words.
        _Walk(None, out).statement(doc, "")
    return out


class _Walk:
    def __init__(self, intents: dict[str, Any] | None, out: list[Issue]) -> None:
        self.out = out
        self.intents = intents
        self.examples: set[str] = set()
        if intents is not None:
            for examples in intents.values():
                if isinstance(examples, list):
                    self.examples.update(_normal(e) for e in examples if isinstance(e, str))

    def statement(self, s: Any, ptr: str) -> None:
        if not isinstance(s, dict):
            return
        for key, value in s.items():
            if key in _CONTAINERS and isinstance(value, list):
                for i, child in enumerate(value):
                    self.statement(child, f"{ptr}/{key}/{i}")
            elif key == "val" and "@def" in s:
                self.statement(value, f"{ptr}/val")
            elif key not in ("id", "note", "once", "scheme"):
                self.expression(value, f"{ptr}/{esc(key)}")
        act = s.get("@act")
        if isinstance(act, str) and is_literal(act) and act[1:-1].strip() == "":
            self.out.append(Issue(f"{ptr}/@act", "This say step has nothing to say: the chat "
                                  "would show an empty bubble. Write what the bot says, or "
                                  "delete the step.", None, "empty_say", "warning"))
        if "if" in s and "await" in s and _reads_input(s["if"]):
            self.out.append(Issue(ptr, "This step checks its condition before it waits for the "
                                  "answer (\"only if\" comes first), so the condition is about "
                                  "the previous input, not the answer to this one. To wait for "
                                  "the answer and then check it, use the suggestion.",
                                  json.dumps(_wait_then_check(s), ensure_ascii=False),
                                  "condition_before_wait", "warning"))

    def expression(self, e: Any, ptr: str) -> None:
        if isinstance(e, list):
            if (self.intents is not None and len(e) == 2 and e[0] == "input"
                    and isinstance(e[1], str) and is_literal(e[1])):
                self._words(e[1][1:-1], f"{ptr}/1")
            for i, x in enumerate(e):
                self.expression(x, f"{ptr}/{i}")
        elif isinstance(e, dict):
            for k, x in e.items():
                self.expression(x, f"{ptr}/{esc(str(k))}")

    def _words(self, words: str, ptr: str) -> None:
        assert self.intents is not None
        if words in self.intents or _normal(words) in self.examples or not words.strip():
            return
        patch = {"intents": {words: [words]}}
        self.out.append(Issue(ptr, f"“{words}” is not an intent of this policy, and no intent "
                              "has it as an example, so this matches only those exact words "
                              f"(“{words} please” would not). Make it an intent with these "
                              "words as its first example, so that the NLU understands other "
                              "ways of saying it (or, for what a backend reports, an intent "
                              "with no examples: an event).", json.dumps(patch, ensure_ascii=False),
                              "input_not_intent", "warning"))


def _reads_input(e: Any) -> bool:
    if type(e) is str and e in READS_INPUT:
        return True
    if isinstance(e, list):
        return (len(e) > 0 and e[0] == "input") or any(_reads_input(x) for x in e)
    if isinstance(e, dict):
        return any(_reads_input(x) for x in e.values())
    return False


def _wait_then_check(s: dict[str, Any]) -> dict[str, Any]:
    """``{if, await, effect}`` as ``{await, @do: [{if, effect}]}``: wait first, then check."""
    outer: dict[str, Any] = {k: s[k] for k in ("id", "note", "once") if k in s}
    inner = {k: v for k, v in s.items() if k not in ("id", "note", "once", "await")}
    return {"await": s["await"], **outer, "@do": [inner]}


__all__ = ["writer_warnings"]
