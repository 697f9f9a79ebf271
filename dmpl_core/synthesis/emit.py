"""The learned program as an editable DMPL policy document.

Shape (its run-time behaviour is exactly ``_model.run``)::

    main: @do [
      count the input (so that every input is followed by one more pass),
      reset the burst counter, sense: set heard/known fluents from the input,
      if burst < MAX_BURST: @fork (greedy) [ one branch per rule, grouped by topic ]
    ]

A branch is ``{"if": conditions, "@do": [acts..., set prev_act ← last_act, last_act ← pattern, set done fluent, burst+1]}``;
the last branch is always eligible and does nothing (wait for more input): greedy order
never reaches it while a rule applies, but a replay may choose it where a transcript shows
the system silent.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

from dmpl_core.synthesis._model import ANY, MAX_BURST, NONE, PREV_START, START, UNREAD, USER, Rule
from dmpl_core.synthesis.andor import AndOrGraph

MAX_EXAMPLES = 20
LAST, PREV = "last_act", "prev_act"  # the step fluents: the last pattern fired and the one before
KIND, USER_KIND = "last_input", "user"  # the kind of the last input: "user" or the event's label


def lit(s: str) -> str:
    """A DMPL string literal."""
    return f"`{s}`"


def _slug(s: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", s.lower()).strip("_") or "x"


class Names:
    """Readable, unique names for steps and fluents."""

    def __init__(self, graph: AndOrGraph, events: set[str]) -> None:
        self.graph = graph
        self.events = events
        self.used: set[str] = {LAST, PREV, KIND, "burst", "inputs"}
        self.step: dict[int, str] = {}
        self.done: dict[int, str] = {}
        self.heard: dict[str, str] = {}
        steps: set[str] = set()
        for i, p in enumerate(graph.patterns):
            base = p.acts[-1]
            name, n = base, 2
            while name in steps:
                name, n = f"{base}#{n}", n + 1
            steps.add(name)
            self.step[i] = name

    def _unique(self, base: str) -> str:
        name, n = base, 2
        while name in self.used:
            name, n = f"{base}_{n}", n + 1
        self.used.add(name)
        return name

    def done_fluent(self, pid: int) -> str:
        if pid not in self.done:
            act = self.graph.patterns[pid].acts[-1]
            head, _, rest = act.partition(".")
            base = f"asked_{_slug(rest)}" if head == "question" and rest else f"said_{_slug(act)}"
            self.done[pid] = self._unique(base)
        return self.done[pid]

    def heard_fluent(self, key: str) -> str:
        if key not in self.heard:
            kind, _, label = key.partition(":")
            if label in self.events:
                base = f"got_{_slug(label)}"
            elif kind == "heardp" and label.startswith("statement."):
                base = f"known_{_slug(label[len('statement.'):])}"
            elif kind == "heardp":
                base = f"heard_any_{_slug(label)}"
            else:
                base = f"heard_{_slug(label)}"
            self.heard[key] = self._unique(base)
        return self.heard[key]


def _intent_contains(prefix: str) -> list[Any]:
    dotted = ["+", lit("."), ["to_str", ["get", lit("intent"), "_input"]], lit(".")]
    return ["&&", ["input"], ["in", lit(f".{prefix}."), dotted]]


def _condition(key: str, names: Names) -> Any:
    kind, _, arg = key.partition(":")
    if key == START:
        return ["==", LAST, lit("start")]
    if key == PREV_START:
        return ["==", PREV, lit("start")]
    if key == ANY:
        return ["input"]
    if key == NONE:
        return ["!", ["input"]]
    if key == USER:
        return ["&&", ["input"], ["==", KIND, lit(USER_KIND)]]
    if key == UNREAD:  # the user said something that the NLU did not read as any intent
        return ["&&", ["input"], ["==", ["get", lit("intent"), "_input"], None]]
    if kind == "at":
        return ["==", LAST, lit(names.step[int(arg)])]
    if kind == "prev":
        return ["==", PREV, lit(names.step[int(arg)])]
    if kind == "done":
        return names.done_fluent(int(arg))
    if kind == "in":
        return ["input", lit(arg)]
    if kind == "inp":
        return _intent_contains(arg)
    return names.heard_fluent(key)


def _conjunction(rule: Rule, names: Names) -> Any:
    parts = [_condition(k, names) for k in sorted(rule.must)]
    parts += [["!", _condition(k, names)] for k in sorted(rule.mustnot)]
    if not parts:
        return True
    return parts[0] if len(parts) == 1 else ["&&", *parts]


def _act(intent: str, text: str | None) -> dict[str, Any]:
    return {"@act": {lit("intent"): lit(intent), lit("text"): None if text is None else lit(text)}}


def _sense(key: str, names: Names) -> dict[str, Any]:
    kind, _, label = key.partition(":")
    test = ["input", lit(label)] if kind == "heard" else _intent_contains(label)
    return {"if": test, "@set": lit(names.heard_fluent(key)), "val": True}


def emit_document(
    graph: AndOrGraph,
    rules: Sequence[Rule],
    events: set[str],
    goals: Sequence[int],
    name: str = "synthesized policy",
    nlu_threshold: float | None = None,
) -> dict[str, Any]:
    """The policy document for ``rules`` learned on ``graph``; with ``nlu_threshold``, the
    document sets its classifier's threshold (``"nlu": {"threshold": t}``)."""
    names = Names(graph, events)
    done_used = sorted({int(k[5:]) for r in rules for k in r.must | r.mustnot if k.startswith("done:")}
                       | set(goals))
    for pid in done_used:
        names.done_fluent(pid)
    branches = []
    for r in rules:
        p = graph.patterns[r.pattern]
        cond = _conjunction(r, names)
        body: list[dict[str, Any]] = [_act(a, t) for a, t in zip(p.acts, p.texts, strict=True)]
        body.append({"@set": lit(PREV), "val": LAST})
        body.append({"@set": lit(LAST), "val": lit(names.step[r.pattern])})
        if r.pattern in names.done:
            body.append({"@set": lit(names.done[r.pattern]), "val": True})
        body.append({"@set": lit("burst"), "val": ["+", "burst", 1]})
        sources = ", ".join(graph.sources.get(r.pattern, []))
        branches.append({"note": f"topic {p.topic}: {' + '.join(p.acts)} (from {sources})",
                         "if": cond, "@do": body})
    branches.append({"note": "otherwise wait: the user may say more (changes nothing)",
                     "@do": []})
    heard_keys = sorted(names.heard)
    sensing = [_sense(k, names) for k in heard_keys]
    kinds: list[dict[str, Any]] = []
    if any(USER in r.must | r.mustnot for r in rules):
        kinds = [{"note": "the kind of the last input: the user's, or a backend event",
                  "if": ["input"], "@set": lit(KIND), "val": lit(USER_KIND)}]
        kinds += [{"if": ["input", lit(e)], "@set": lit(KIND), "val": lit(e)}
                  for e in sorted(events)]
    fluents: dict[str, Any] = {LAST: "start", PREV: "start", "burst": 0, "inputs": 0}
    if kinds:
        fluents[KIND] = "none"
    fluents.update({n: False for n in names.done.values()})
    fluents.update({names.heard[k]: False for k in heard_keys})
    utility = [{"if": names.done[g], "reward": 10} for g in goals]
    intents = {label: ex[:MAX_EXAMPLES] for label, ex in sorted(graph.examples.items()) if ex}
    main = {"@do": [
        {"note": "count inputs: every input is followed by one more pass",
         "if": ["input"], "@set": lit("inputs"), "val": ["+", "inputs", 1]},
        {"if": ["input"], "@set": lit("burst"), "val": 0},
        *kinds,
        *sensing,
        {"note": f"at most {MAX_BURST} action patterns per input",
         "if": ["<", "burst", MAX_BURST], "@fork": branches},
    ]}
    doc: dict[str, Any] = {
        "dmpl": "1.0",
        "name": name,
        "description": "Learned by Plan-MCMC from transcripts; each branch of the main fork is "
        "an action pattern guarded by the conditions the search kept.",
        "fluents": fluents,
        "intents": intents,
        **({} if nlu_threshold is None else {"nlu": {"threshold": nlu_threshold}}),
        "main": main,
    }
    if utility:
        doc["utility"] = utility
    return doc
