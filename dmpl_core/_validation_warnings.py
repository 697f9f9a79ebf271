"""Whole-program warnings (§8.1): unbound symbols, acts without awaits, impure @use components."""

from __future__ import annotations

import re

from dmpl_core._suggest import did_you_mean, fold, near_miss
from dmpl_core._validation_names import BUILTIN_OPERATORS, BUILTIN_SYMBOLS
from dmpl_core._validation_walk import COMPONENT, FLUENT, HEAD, KEY, NAME, Walker
from dmpl_core.errors import Issue

# text a writer meant to say rather than a variable name
_TEXTY = re.compile(r"\s|[.,!?;:'\"]")
# fuzzy matching costs O(pool) per name: bound it so huge programs stay fast
_FUZZY_POOL = 5000
_FUZZY_SEARCHES = 200
_BUILTIN_LIST = sorted(BUILTIN_OPERATORS)


def program_warnings(w: Walker) -> list[Issue]:
    """Warnings that need the whole program's facts."""
    out = _unbound(w)
    out.extend(_impure_uses(w))
    acts = _acts_without_await(w)
    if acts is not None:
        out.append(acts)
    return out


def _unbound(w: Walker) -> list[Issue]:
    bound = w.bound
    out: list[Issue] = []
    cache: dict[tuple[str, int], tuple[str, str | None, str]] = {}
    hints: _Hints | None = None
    for name, parent, child, role in w.uses:
        if name in bound:
            continue
        key = (name, role)
        hit = cache.get(key)
        if hit is None:
            if hints is None:
                hints = _Hints(w)
            hit = cache[key] = _explain(w, hints, name, role)
        message, suggestion, code = hit
        out.append(Issue(f"{parent}/{child}", message, suggestion, code, "warning"))
    return out


class _Hints:
    """Near misses among the names a program binds, with bounded work per program."""

    def __init__(self, w: Walker) -> None:
        self.values = sorted(w.bound | BUILTIN_SYMBOLS)
        self.heads = sorted(w.bound | BUILTIN_OPERATORS)
        self.folded: dict[str, str] = {}
        for n in self.values:
            self.folded.setdefault(fold(n), n)
        self.searches = _FUZZY_SEARCHES

    def value(self, name: str) -> str | None:
        return self._find(name, self.values, 0.75)

    def head(self, name: str) -> str | None:
        hit = self._fuzzy(name, _BUILTIN_LIST, 0.7)
        return hit if hit is not None else self._find(name, self.heads, 0.7)

    def _find(self, name: str, pool: list[str], cutoff: float) -> str | None:
        same = self.folded.get(fold(name))
        if same is not None and same != name:
            return same
        return self._fuzzy(name, pool, cutoff)

    def _fuzzy(self, name: str, pool: list[str], cutoff: float) -> str | None:
        if self.searches <= 0 or len(pool) > _FUZZY_POOL:
            return None
        self.searches -= 1
        return near_miss(name, pool, cutoff)


def _explain(w: Walker, hints: _Hints, name: str, role: int) -> tuple[str, str | None, str]:
    """(message, suggestion, code) for one unbound plain string in one role."""
    lit = f"`{name}`"
    if role == HEAD:
        hint = hints.head(name)
        return (f'"{name}" is not a built-in operator, and no operator or variable of that '
                f"name is defined in this program (with @def or @set).{did_you_mean(hint)}",
                hint, "unbound_symbol")
    if role == NAME:
        return (f'"{name}" without backticks means the name stored in a variable called '
                f"{name}, but there is no such variable. To use the name {name} itself, "
                f'write "{lit}".', lit, "probably_literal")
    if role == COMPONENT and name in w.components:
        return (f'"{name}" without backticks means the component name stored in a variable '
                f"called {name}, but there is no such variable. To name the component {name}, "
                f'write "{lit}".', lit, "probably_literal")
    if role == KEY:
        return (f'The key "{name}" without backticks is taken from a variable called {name}, '
                f"but there is no such variable. To use the word {name} as the key, write "
                f'"{lit}".', lit, "probably_literal")
    if role == FLUENT:
        hint = hints.value(name)
        return (f'This utility rule reads the variable "{name}", but nothing in the program '
                f"sets it.{did_you_mean(hint)}", hint, "unbound_symbol")
    if _TEXTY.search(name):
        return (f'"{name}" looks like text, but a plain string is a variable name in DMPL '
                f'and no variable of that name exists. To use it as text, write "{lit}".',
                lit, "probably_literal")
    hint = hints.value(name)
    tail = (did_you_mean(hint) if hint is not None else
            f' If you meant the text itself, write "{lit}".')
    return (f'"{name}" is not set anywhere in this program, so it will read as null.{tail}',
            hint, "unbound_symbol")


def _impure_uses(w: Walker) -> list[Issue]:
    out: list[Issue] = []
    for name, use_ptr in w.used_components.items():
        facts = w.roots.get(name)
        if facts is None:
            continue
        found = [(p, '"@act"') for p in facts.acts] + [(p, '"await"') for p in facts.awaits]
        found += [(p, '"@run"') for _, p in facts.runs]
        for ptr, what in sorted(found):
            out.append(Issue(ptr, f'Component "{name}" is loaded with "@use" (at {use_ptr}), '
                             f"which runs it in a sandbox where {what} is not allowed: running "
                             "it will stop the program with a purity_error. Use \"@run\" to "
                             "call a component that talks to the user.", None,
                             "impure_operator", "warning"))
    return out


def _acts_without_await(w: Walker) -> Issue | None:
    main = w.roots.get(None)
    if main is None or w.has_utility or w.main_pointer is None:
        return None
    seen: set[str | None] = {None}
    todo = [main]
    acts: list[str] = []
    while todo:
        facts = todo.pop()
        if facts.awaits or facts.reads_input or facts.onces or (facts is main and facts.pops):
            return None
        acts.extend(facts.acts)
        for name, _ in facts.runs:
            if name is None:
                return None  # a computed @run may reach an await we cannot see
            if name not in seen and name in w.roots:
                seen.add(name)
                todo.append(w.roots[name])
    if not acts:
        return None
    return Issue(w.main_pointer, "This program says things (the first \"@act\" is at "
                 f"{acts[0] or 'the top statement'}) but never waits for the user: main and the components it runs have no \"await\", "
                 "never check the input, and have no \"once\" or \"@pop\", so every pass acts "
                 "again until the act budget runs out. Add \"await\": [\"input\"] where it should wait for an answer.",
                 None, "acts_without_await", "warning")
