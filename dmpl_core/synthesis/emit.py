"""The learned program as an editable DMPL policy document.

Shape (its run-time behaviour is exactly ``_model.run``)::

    main: @do [
      what the bot keeps track of (before each rule): reset the burst counter on an input,
        the kind of the input (the user's or a backend event), heard/known fluents, the
        order slots the input names (``_slots``: one block per slot),
      if burst < MAX_BURST: @fork (greedy) [ one branch per rule, grouped by situation ],
      what the bot keeps track of (after a rule): the step it just did becomes last_act,
        the one before prev_act, and the burst counter goes up
    ]

A branch is ``{"note": "<situation>: <when> → <acts> (evidence)", "if": conditions, "@do":
[acts..., step ← pattern, done fluent?]}``: what it says, and the one name the shared tail
reads. An act whose label is a template says it filled from the slots' fluents, in the
studio's say-template form (``["+", "`statement.`", ["to_str", "flavor"], …]``). The last branch is always eligible and does nothing (wait for more input): greedy
order never reaches it while a rule applies, but a replay may choose it where a transcript
shows the system silent.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

from dmpl_core.synthesis._evidence import Evidence, evidence
from dmpl_core.synthesis._model import (
    ANY,
    MAX_BURST,
    NONE,
    PREV_START,
    START,
    SURE,
    UNREAD,
    USER,
    WAIT,
    Compiled,
    Rule,
)
from dmpl_core.synthesis._slots import MARK, SlotScheme
from dmpl_core.synthesis._wording import quote, rule_words
from dmpl_core.synthesis.andor import AndOrGraph

MAX_EXAMPLES = 20
LAST, PREV = "last_act", "prev_act"  # the step fluents: the last pattern fired and the one before
KIND, USER_KIND = "last_input", "user"  # the kind of the last input: "user" or the event's label
STEP = "step"  # set by the rule that fired in this pass; the shared tail moves it into last_act
BURST = "burst"
KEEPS_TRACK = "What the bot keeps track of"  # the notes that mark the bookkeeping statements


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
        self.used: set[str] = {LAST, PREV, KIND, STEP, BURST}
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
            words = re.split(r"[._\-]+", act.lower())
            if head == "question" and rest:
                base = f"asked_{_slug(rest)}"
            elif "ask" in words[:-1]:
                base = "asked_" + _slug("_".join(words[words.index("ask") + 1:]))
            elif "inform" in words[:-1]:
                base = "told_" + _slug("_".join(words[words.index("inform") + 1:]))
            else:
                base = f"said_{_slug(act)}"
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
    """``_model.matches_prefix`` on the visible input's intent."""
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
    if key == SURE:  # the input's intent is held with at least the graph's confidence
        assert names.graph.sure is not None, "a confident-reading rule needs the graph's level"
        return ["&&", ["input"], [">=", "_confidence", names.graph.sure]]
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


def rules_at(doc: dict[str, Any]) -> int:
    """The index in ``main``'s ``@do`` of a learned policy's rules (its one ``@fork``)."""
    return next(i for i, x in enumerate(doc["main"]["@do"]) if "@fork" in x)


def rules_of(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """The branches of a learned policy's rules fork (the last one waits)."""
    fork: list[dict[str, Any]] = doc["main"]["@do"][rules_at(doc)]["@fork"]
    return fork


def _conjunction(rule: Rule, names: Names) -> Any:
    parts = [_condition(k, names) for k in sorted(rule.must)]
    parts += [["!", _condition(k, names)] for k in sorted(rule.mustnot)]
    if not parts:
        return True
    return parts[0] if len(parts) == 1 else ["&&", *parts]


def act_text(intent: str, texts: Mapping[str, str], fallback: str | None) -> str:
    """The words an act says: the most typical utterance of its label in the transcripts,
    else the pattern's own, else the label in brackets (STAR's ``query`` has no words: the
    wizard pressed a button), so every learned act carries text."""
    return texts.get(intent) or fallback or f"({intent})"


def _filled(template: str, slots: frozenset[str]) -> Any:
    """A string with ``{slot}`` marks (of the order slots named in ``slots``) as the
    expression that fills them from the slots' fluents (``_slots``), in the studio's
    say-template form; a string without any as its literal."""
    pieces: list[Any] = []
    at = 0
    for m in MARK.finditer(template):
        if m.group(1) not in slots:
            continue
        if m.start() > at:
            pieces.append(lit(template[at:m.start()]))
        pieces.append(["to_str", m.group(1)])
        at = m.end()
    if at < len(template) or not pieces:
        pieces.append(lit(template[at:]))
    return ["+", *pieces] if len(pieces) > 1 else pieces[0]


def _act(intent: str, text: str, slots: frozenset[str] = frozenset()) -> dict[str, Any]:
    return {"@act": {lit("intent"): _filled(intent, slots), lit("text"): _filled(text, slots)}}


def _slot_sensing(scheme: SlotScheme) -> list[dict[str, Any]]:
    """One block per order slot: the value of it the input names, if any (the last named
    wins), as ``SlotScheme.heard``."""
    return [{"note": f"{KEEPS_TRACK}: the {s.name.replace('_', ' ')} the user named last "
                     f"(one of {', '.join(s.values)}; {s.default} until one is named)",
             "if": ["input"],
             "@do": [{"if": _intent_contains(v), "@set": lit(s.name), "val": lit(v)}
                     for v in s.values]}
            for s in scheme.slots]


def _sense(key: str, names: Names) -> dict[str, Any]:
    kind, _, label = key.partition(":")
    test = ["input", lit(label)] if kind == "heard" else _intent_contains(label)
    return {"if": test, "@set": lit(names.heard_fluent(key)), "val": True}


def _situation(rule: Rule) -> str | None:
    """The one step key (``at:i`` or the start) a rule's conditions require, else None."""
    keys = [k for k in rule.must if k.startswith("at:")]
    return keys[0] if len(keys) == 1 else None


def grouped(rules: Sequence[Rule]) -> list[Rule]:
    """The rules with every run of consecutive *situated* rules (each requiring one value of
    ``last_act``) sorted by situation: the start first, then in the patterns' first-seen
    order. Rules of different situations are never eligible together, and rules of one
    situation keep their order, so in every state the eligible branches, and their order,
    are what they were: greedy choice and teacher forcing do not change."""
    def rank(r: Rule) -> int:
        key = _situation(r)
        assert key is not None
        return -1 if key == START else int(key[3:])

    out: list[Rule] = []
    run: list[Rule] = []
    for r in [*rules, None]:
        if r is not None and _situation(r) is not None:
            run.append(r)
            continue
        out.extend(sorted(run, key=rank))
        run = []
        if r is not None:
            out.append(r)
    return out


def _evidence_words(ev: Evidence) -> str:
    if not ev.applicable:
        return "never applied in training: a fallback"
    where = ", ".join(ev.sources) if ev.sources else "no transcript"
    if ev.transcripts > len(ev.sources):
        where += f" and {ev.transcripts - len(ev.sources)} more"
    return f"held {ev.held} of {ev.applicable} times in training ({where})"


def emit_document(
    graph: AndOrGraph,
    rules: Sequence[Rule],
    events: set[str],
    goals: Sequence[int],
    name: str = "synthesized policy",
    nlu_threshold: float | None = None,
    texts: Mapping[str, str] | None = None,
    walked: AndOrGraph | None = None,
) -> dict[str, Any]:
    """The policy document for ``rules`` learned on ``graph``; with ``nlu_threshold``, the
    document sets its classifier's threshold (``"nlu": {"threshold": t}``). ``texts`` gives
    each action label its typical utterance; the notes' evidence is counted on ``walked``'s
    parse graphs (the transcripts as they are labelled; default ``graph``)."""
    texts = texts or {}
    names = Names(graph, events)
    slots = graph.slots.slots if graph.slots is not None else ()
    slot_names = frozenset(s.name for s in slots)
    names.used.update(slot_names)
    done_used = sorted({int(k[5:]) for r in rules for k in r.must | r.mustnot if k.startswith("done:")}
                       | set(goals))
    for pid in done_used:
        names.done_fluent(pid)
    rules = grouped(rules)
    proofs = evidence(Compiled(graph), rules, walked or graph)

    def step_act(i: int) -> tuple[str, str | None]:
        p = graph.patterns[i]
        return p.acts[-1], texts.get(p.acts[-1]) or p.texts[-1]

    def fluent_name(key: str) -> str:
        return names.done_fluent(int(key[5:])) if key.startswith("done:") else names.heard_fluent(key)

    branches = []
    for r, ev in zip(rules, proofs, strict=True):
        if r.pattern == WAIT:  # a branch that does nothing, where the logs wait for the user
            words = rule_words(r, step_act, fluent_name, "wait for the user", events,
                               graph.examples)
            branches.append({"note": f"{words} — {_evidence_words(ev)}",
                             "if": _conjunction(r, names), "@do": []})
            continue
        p = graph.patterns[r.pattern]
        said = [act_text(a, texts, t) for a, t in zip(p.acts, p.texts, strict=True)]
        body: list[dict[str, Any]] = [_act(a, t, slot_names)
                                      for a, t in zip(p.acts, said, strict=True)]
        body.append({"@set": lit(STEP), "val": lit(names.step[r.pattern])})
        if r.pattern in names.done:
            body.append({"@set": lit(names.done[r.pattern]), "val": True})
        # an act with words is said; one without (a backend query) is named
        acts = ", then ".join(f"say {quote(t)}" if texts.get(a) or t0 else a
                              for a, t, t0 in zip(p.acts, said, p.texts, strict=True))
        words = rule_words(r, step_act, fluent_name, acts, events, graph.examples)
        branches.append({"note": f"{words} — {_evidence_words(ev)}", "if": _conjunction(r, names),
                         "@do": body})
    branches.append({"note": "otherwise wait: the user may say more (changes nothing)",
                     "@do": []})
    heard_keys = sorted(names.heard)
    sensing = [_sense(k, names) for k in heard_keys]
    if graph.slots is not None:
        sensing += _slot_sensing(graph.slots)
    kinds: list[dict[str, Any]] = []
    if any(USER in r.must | r.mustnot for r in rules):
        kinds = [{"note": "the kind of the last input: the user's, or a backend event",
                  "if": ["input"], "@set": lit(KIND), "val": lit(USER_KIND)}]
        kinds += [{"if": ["input", lit(e)], "@set": lit(KIND), "val": lit(e)}
                  for e in sorted(events)]
    fluents: dict[str, Any] = {n: False for n in names.done.values()}
    fluents.update({names.heard[k]: False for k in heard_keys})
    fluents.update({s.name: s.default for s in slots})
    fluents.update({LAST: "start", PREV: "start", STEP: None, BURST: 0})
    if kinds:
        fluents[KIND] = "none"
    utility = [{"if": names.done[g], "reward": 10} for g in goals]
    intents = {label: ex[:MAX_EXAMPLES] for label, ex in sorted(graph.examples.items()) if ex}
    # A backend event is an intent with no examples: the NLU never reads it from words, only an
    # input that names it matches (docs/nlu.md), and the validator knows it for an intent.
    intents.update({e: [] for e in sorted(events) if e not in intents})
    before = {"note": f"{KEEPS_TRACK}, before each rule: a new input starts a new burst of at "
              f"most {MAX_BURST} rules; the kind of input (the user's or a backend event) and "
              "what the user has said so far are noted for the rules' conditions",
              "@do": [{"if": ["input"], "@set": lit(BURST), "val": 0}, *kinds, *sensing]}
    after = {"note": f"{KEEPS_TRACK}, after a rule: the step it just did becomes last_act "
             "(the one before, prev_act), and the burst counts one more rule",
             "if": ["!=", STEP, None], "@do": [
                 {"@set": lit(PREV), "val": LAST},
                 {"@set": lit(LAST), "val": STEP},
                 {"@set": lit(BURST), "val": ["+", BURST, 1]},
                 {"@set": lit(STEP), "val": None}]}
    main = {"@do": [
        before,
        {"note": f"the rules, grouped by situation; the first that applies is taken (at most "
                 f"{MAX_BURST} per input)",
         "if": ["<", BURST, MAX_BURST], "@fork": branches},
        after,
    ]}
    doc: dict[str, Any] = {
        "dmpl": "1.0",
        "name": name,
        "description": "Learned by Plan-MCMC from transcripts. Each option of the main choice "
        "is a rule: in a situation (what the bot did last), when the user or the backend says "
        "something, the bot says what the transcripts say; its note gives the evidence. What "
        f"the bot keeps track of ({LAST}, {PREV}, {STEP}, {BURST}"
        f"{', ' + KIND if kinds else ''}) is updated before and after the rules only.",
        "fluents": fluents,
        "intents": intents,
        **({} if nlu_threshold is None else {"nlu": {"threshold": nlu_threshold}}),
        "main": main,
    }
    if utility:
        doc["utility"] = utility
    return doc
