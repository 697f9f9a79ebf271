"""Learned rules in words, for the notes a writer reads: "after asking for the location:
when the user says something like “in Paris” → say “…”"."""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping

from dmpl_core.synthesis._model import ANY, NONE, PREV_START, START, SURE, UNREAD, USER, Rule

MAX_QUOTE = 48
_WH = {"what", "which", "who", "whom", "whose", "where", "when", "why", "how", "whether", "if"}


def quote(text: str) -> str:
    """A short quotation of an utterance."""
    text = " ".join(text.split())
    return f"“{text if len(text) <= MAX_QUOTE else text[:MAX_QUOTE - 1].rstrip() + '…'}”"


def _tokens(label: str) -> list[str]:
    """The words of a label; an order slot (``{flavor}``, ``_slots``) stays one word."""
    return re.findall(r"\{[a-z0-9_]+\}|[^._\-\s{}]+", label)


def act_phrase(label: str, text: str | None) -> str:
    """What the bot was doing when it said ``label``: "asking for the location", "telling
    the forecast", "asking about cavities", else "saying “…”" (or the label itself)."""
    words = _tokens(label)
    low = [w.lower() for w in words]
    if low and low[0] == "question" and len(words) > 1:
        if low[1] in _WH:  # question.what-user-wants: "asking what the user wants"
            return "asking " + " ".join(words[1:])
        return "asking about the " + " ".join(words[1:])
    for verb, phrase in (("ask", "asking for the "), ("inform", "telling the "),
                         ("request", "asking for the "), ("confirm", "confirming the ")):
        if verb in low[:-1]:
            return phrase + " ".join(words[low.index(verb) + 1:])
    return f"saying {quote(text)}" if text else f"“{label}”"


def _input_phrase(key: str, events: set[str], example: Callable[[str], str | None]) -> str:
    kind, _, arg = key.partition(":")
    if key == ANY:
        return "after any input"
    if key == NONE:
        return "right away (no new input)"
    if key == USER:
        return "when the user says anything"
    if key == UNREAD:
        return "when the user says something the bot cannot read"
    if key == SURE:  # the reading's confidence is at least the policy's level
        return "the bot is sure what they meant"
    if kind == "in" and arg in events:
        return f"when the backend reports {arg}"
    if kind == "in":
        ex = example(arg)
        if arg.startswith("user."):  # a pseudo-intent: what users said before this act
            return f"when the user says something like {quote(ex)}" if ex else f"when the user says {arg}"
        return f"when the user says {arg}" + (f" (like {quote(ex)})" if ex else "")
    if kind == "inp":
        return f"when the user says anything about {arg}"
    return key


def rule_words(rule: Rule, step_act: Callable[[int], tuple[str, str | None]],
               condition_name: Callable[[str], str], acts: str, events: set[str],
               examples: Mapping[str, list[str]]) -> str:
    """"<situation>: <when> → <acts>" for one rule. ``step_act(i)`` is pattern i's last act
    and its text, ``condition_name(key)`` a fluent's name for done/heard keys."""
    def example(label: str) -> str | None:
        found = examples.get(label) or []
        return found[0] if found else None

    situation: list[str] = []
    when: list[str] = []
    also: list[str] = []
    for key in sorted(rule.must):
        kind, _, arg = key.partition(":")
        if key == START:
            situation.append("at the start")
        elif kind == "at":
            situation.append("after " + act_phrase(*step_act(int(arg))))
        elif key == PREV_START:
            if START not in rule.must:
                also.append("the bot has done at most one step")
        elif kind == "prev":
            also.append("before that, " + act_phrase(*step_act(int(arg))))
        elif kind in ("in", "inp") or key in (ANY, NONE, USER, UNREAD, SURE):
            when.append(_input_phrase(key, events, example))
        else:
            also.append(condition_name(key))
    for key in sorted(rule.mustnot):
        if key == NONE:
            when.append("after any input")
        elif key.partition(":")[0] in ("in", "inp") or key in (ANY, USER, UNREAD):
            when.append("unless " + _input_phrase(key, events, example).removeprefix("when "))
        elif key.startswith(("at:", "prev:")) or key in (START, PREV_START):
            also.append("not " + ("at the start" if key in (START, PREV_START)
                                  else act_phrase(*step_act(int(key.partition(':')[2])))))
        else:
            also.append("not " + condition_name(key))
    # a confident reading decides whatever the history says (``_backoff``, the confident layer)
    head = " and ".join(situation) or ("whatever came before" if SURE in rule.must
                                       else "in any situation")
    if also:
        head += " (" + "; ".join(also) + ")"
    return f"{head}: {' and '.join(when) or 'whenever it applies'} → {acts}"
