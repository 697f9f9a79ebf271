"""Order slots: action labels composed from what the user named.

Some corpora compose a system label from the user's own labels: after ``statement.cake``
and ``statement.flavor.vanilla`` the system says ``statement.cake.ready.vanilla.layer``. A
policy that learns whole labels cannot say the one for an order it never saw. So, before
anything is learned, each system-label token that the user's labels *named* earlier in the
conversation (a user label's last token, or any token after the first of a label of four or
more) becomes a slot, ``statement.{cake_or_cupcakes}.ready.{flavor}.{layer_or_cheesecake_or_sponge}``
(names: ``_name``), in the label
and, where the value is a word of it, in the utterance.

A slot is a class of values: the tokens seen at one position of one template, joined with
those seen at the same place of the same user label (``statement.flavor.*``: every flavour
the users named), classes that share a value being one. At run time a slot is a fluent
holding the value of its class that the latest input named (a value is *named* when
``.value.`` stands in ``.intent.``), at first its most frequent value; an act's label and
words are filled from the fluents. The emitted document (``emit.py``) and the executor
(``model_replay.py``) both do exactly ``SlotScheme.heard`` and ``SlotScheme.fill``.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

from dmpl_core.synthesis._model import matches_prefix
from dmpl_core.synthesis.transcripts import Transcript

MARK = re.compile(r"\{([a-z0-9_]+)\}")
MAX_NAME_VALUES = 3  # a slot named by its values lists at most this many


def named(label: str) -> list[str]:
    """The tokens a user label names: its last, or every one after the first of a label of
    four tokens or more (``statement.cake.amaretto.sponge``)."""
    parts = label.split(".")
    if len(parts) < 2:
        return []
    return parts[1:] if len(parts) >= 4 else parts[-1:]


def template_of(expr: Any) -> str | None:
    """A learned act's label or words as written: a literal's text, or a filled template
    (``["+", "`statement.`", ["to_str", "flavor"]]``) with its slots as ``{flavor}``; None
    for any other expression."""
    def piece(e: Any) -> str | None:
        if isinstance(e, str) and len(e) >= 2 and e[0] == e[-1] == "`":
            return e[1:-1]
        if (isinstance(e, list) and len(e) == 2 and e[0] == "to_str" and isinstance(e[1], str)
                and MARK.fullmatch(f"{{{e[1]}}}")):
            return f"{{{e[1]}}}"
        return None

    parts = [piece(e) for e in expr[1:]] if isinstance(expr, list) and expr[:1] == ["+"] else [
        piece(expr)]
    return None if any(p is None for p in parts) else "".join(p or "" for p in parts)


def fits(template: str, label: str) -> bool:
    """Whether ``label`` is ``template`` with each slot filled by one token."""
    pieces: list[str] = []
    at = 0
    for m in MARK.finditer(template):
        pieces += [re.escape(template[at:m.start()]), r"[^.]+"]
        at = m.end()
    pieces.append(re.escape(template[at:]))
    return re.fullmatch("".join(pieces), label) is not None


@dataclass(frozen=True)
class Slot:
    """One fluent of the order: its values in the order they are tested (a later one
    named by the same input wins) and the one it holds before any is named."""

    name: str
    values: tuple[str, ...]
    default: str


@dataclass(frozen=True)
class SlotScheme:
    """The slots learned from a log, and how labels and words are templated and filled."""

    slots: tuple[Slot, ...]

    @cached_property
    def _of(self) -> dict[str, Slot]:
        return {v: s for s in self.slots for v in s.values}

    def slot_of(self, value: str) -> Slot | None:
        return self._of.get(value)

    # -- run time (the document and the executor) ----------------------------------------
    def initial(self) -> tuple[str, ...]:
        return tuple(s.default for s in self.slots)

    def heard(self, values: tuple[str, ...], label: str | None) -> tuple[str, ...]:
        """The slots' values after an input with intent ``label``."""
        if label is None:
            return values
        out = list(values)
        for k, s in enumerate(self.slots):
            for v in s.values:
                if matches_prefix(label, v):  # ``.v.`` stands in ``.label.``
                    out[k] = v
        return tuple(out)

    def fill(self, template: str, values: tuple[str, ...]) -> str:
        if "{" not in template:
            return template
        at = {s.name: v for s, v in zip(self.slots, values, strict=True)}
        return MARK.sub(lambda m: at.get(m.group(1), m.group(0)), template)

    # -- learning time ---------------------------------------------------------------------
    def templated(self, t: Transcript) -> Transcript:
        """``t`` with its system labels (and their words) templated."""
        turns = list(t.turns)
        for i, label, said in _system_labels(t):
            slotted = _slotted(label, said, self)
            if slotted is None:
                continue
            intent, filled = slotted
            text = turns[i].text
            if text:
                for value, name in filled:
                    text = re.sub(rf"\b{re.escape(value)}\b", f"{{{name}}}", text,
                                  flags=re.IGNORECASE)
            turns[i] = replace(turns[i], intent=intent, text=text)
        return replace(t, turns=tuple(turns)) if turns != list(t.turns) else t


def _system_labels(t: Transcript) -> Iterator[tuple[int, str, set[str]]]:
    """Each labelled system turn of ``t`` whose label is not one a user said: its index,
    its label and the tokens the user's labels named before it (``named``)."""
    said: set[str] = set()
    users: set[str] = set()
    for i, turn in enumerate(t.turns):
        label = turn.intent
        if turn.speaker == "user" and turn.labelled and label:
            users.add(label)
            said.update(named(label))
        elif turn.speaker == "system" and turn.labelled and label and label not in users:
            yield i, label, said


def _slotted(label: str, said: set[str], scheme: SlotScheme | None
             ) -> tuple[str, list[tuple[str, str]]] | None:
    """The template of a system label (its said tokens as slots) and the (value, slot name)
    pairs; None when nothing of it was said. Without a scheme the slots are unnamed."""
    head, *rest = label.split(".")
    filled: list[tuple[str, str]] = []
    parts = [head]
    for p in rest:
        slot = scheme.slot_of(p) if scheme is not None else None
        if p in said and (scheme is None or slot is not None):
            name = slot.name if slot is not None else ""
            filled.append((p, name))
            parts.append(f"{{{name}}}")
        else:
            parts.append(p)
    return (".".join(parts), filled) if filled else None


class _Classes:
    """Union-find over tokens."""

    def __init__(self) -> None:
        self.up: dict[str, str] = {}

    def find(self, x: str) -> str:
        self.up.setdefault(x, x)
        while self.up[x] != x:
            self.up[x] = self.up[self.up[x]]
            x = self.up[x]
        return x

    def join(self, values: Iterable[str]) -> None:
        first: str | None = None
        for v in values:
            if first is None:
                first = self.find(v)
            else:
                self.up[self.find(v)] = first


def learn_slots(transcripts: Iterable[Transcript]) -> SlotScheme | None:
    """The order slots of a log (one pass over it); None when no system label is composed
    from the user's."""
    learner = SlotLearner()
    for t in transcripts:
        learner.add(t)
    return learner.scheme()


class SlotLearner:
    """``learn_slots`` one transcript at a time, alongside another pass over a log."""

    def __init__(self) -> None:
        self.at: dict[tuple[str, int], set[str]] = {}  # (template, position) -> its values
        self.near: dict[tuple[str, ...], set[str]] = {}  # a user label, a named token as '*'
        self.used: Counter[str] = Counter()  # how often each value filled a system label

    def add(self, t: Transcript) -> None:
        for turn in t.turns:
            if turn.speaker == "user" and turn.labelled and turn.intent:
                parts = turn.intent.split(".")
                for token in named(turn.intent):
                    where = tuple("*" if p == token else p for p in parts)
                    self.near.setdefault(where, set()).add(token)
        for _, label, said in _system_labels(t):
            slotted = _slotted(label, said, None)
            if slotted is None:
                continue
            template, filled = slotted
            for k, (v, _) in enumerate(filled):
                self.at.setdefault((template, k), set()).add(v)
            self.used.update(v for v, _ in filled)

    def scheme(self) -> SlotScheme | None:
        return _scheme(self.at, self.near, self.used)


def _scheme(at: dict[tuple[str, int], set[str]], near: dict[tuple[str, ...], set[str]],
            used: Counter[str]) -> SlotScheme | None:
    if not at:
        return None
    classes = _Classes()
    for values in at.values():
        classes.join(sorted(values))
    for values in near.values():
        classes.join(sorted(values))
    members: dict[str, list[str]] = {}
    for v in sorted({v for values in at.values() for v in values}):
        members.setdefault(classes.find(v), [])
    for v in sorted({v for s in (*at.values(), *near.values()) for v in s}):
        root = classes.find(v)
        if root in members:
            members[root].append(v)
    every_value = {v for vs in members.values() for v in vs}
    taken: set[str] = set()
    slots = []
    for group in sorted(members.values(), key=lambda vs: -max(used[v] for v in vs)):
        ranked = sorted(group, key=lambda v: (-used[v], v))
        name = _unique(_name(ranked, near, every_value), taken)
        slots.append(Slot(name, tuple(group), ranked[0]))
    return SlotScheme(tuple(slots))


def _name(ranked: Sequence[str], near: dict[tuple[str, ...], set[str]],
          every_value: set[str]) -> str:
    """A readable name: the word before the slot in the user's labels when it is one
    (``statement.flavor.*`` → ``flavor``), else the values, most used first
    (``cake_or_cupcakes``)."""
    mine = set(ranked)
    words: Counter[str] = Counter()
    for where, tokens in near.items():
        if tokens & mine and "*" in where:
            k = where.index("*")
            if k >= 2 and where[k - 1] not in every_value:
                words[where[k - 1]] += len(tokens & mine)
    if words:
        return _slug(words.most_common(1)[0][0])
    shown = list(ranked[:MAX_NAME_VALUES])
    return _slug("_or_".join(shown) + ("_etc" if len(ranked) > MAX_NAME_VALUES else ""))


def _slug(s: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", s.lower()).strip("_") or "slot"


def _unique(base: str, taken: set[str]) -> str:
    name, n = base, 2
    while name in taken:
        name, n = f"{base}_{n}", n + 1
    taken.add(name)
    return name


class Templated:
    """A transcript source with its system labels templated, read again on each pass."""

    def __init__(self, source: Iterable[Transcript], scheme: SlotScheme) -> None:
        self.source, self.scheme = source, scheme

    def __iter__(self) -> Iterator[Transcript]:
        return (self.scheme.templated(t) for t in self.source)
