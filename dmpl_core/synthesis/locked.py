"""Ours + Human: the locked statements of a base policy kept in a synthesized one.

The rule (docs/synthesis.md, "Starting from a policy"): a locked *fork branch* becomes a
branch of the synthesized main fork, before every learned branch, in the base's order, with
the guards that enclosed it; any other locked statement runs every pass, before that fork.
Each locked statement is kept as the same JSON; what it reads stays defined.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from typing import Any

from dmpl_core._validation_locks import LOCK, Lock, find_locks
from dmpl_core.errors import Issue, ValidationError
from dmpl_core.synthesis._slots import fits, template_of
from dmpl_core.synthesis.emit import rules_at
from dmpl_core.validation import validate

KEPT = f"{LOCK} kept from the base: "  # the note of the branch that carries a locked branch


def base_locks(base: Any) -> list[Lock]:
    """The locked statements of ``base``; a ValidationError for an invalid base or a bad lock."""
    if not isinstance(base, dict) or "dmpl" not in base:
        raise ValidationError([Issue("", "The base must be a policy document (with \"dmpl\").",
                                     code="bad_base")])
    report = validate(base)
    if not report.valid:
        raise ValidationError(report.errors)
    locks, issues = find_locks(base)
    if issues:
        raise ValidationError([Issue(i.pointer, i.message, i.suggestion, i.code) for i in issues])
    return locks


def _tokens(x: Any) -> Iterator[str]:
    """Every string in ``x`` (keys too), without its literal backticks."""
    if isinstance(x, str):
        yield x.strip("`")
    elif isinstance(x, dict):
        for k, v in x.items():
            yield k.strip("`")
            yield from _tokens(v)
    elif isinstance(x, list):
        for v in x:
            yield from _tokens(v)


def _conj(guards: list[Any]) -> Any:
    return guards[0] if len(guards) == 1 else ["&&", *guards]


def _intents(stmt: Any) -> list[str]:
    """The intents of the acts in ``stmt`` whose payload names a literal intent, or one
    filled from the order's slots (as its template, ``_slots.template_of``), in order."""
    out: list[str] = []
    if isinstance(stmt, dict):
        act = stmt.get("@act")
        if isinstance(act, dict):
            v = template_of(act.get("`intent`"))
            if v:
                out.append(v)
        for k, v in stmt.items():
            if k != "@act":
                out.extend(_intents(v))
    elif isinstance(stmt, list):
        for v in stmt:
            out.extend(_intents(v))
    return out


Step = tuple[str, str | None]  # a learned step's name and its done fluent


def learned_steps(fork: list[dict[str, Any]]) -> list[tuple[list[str], Step]]:
    """Each learned branch's act intents and its step (in fork order)."""
    out = []
    for branch in fork:
        step = done = None
        for s in branch.get("@do", []):
            if s.get("@set") == "`step`":
                step = s["val"].strip("`")
            elif "@set" in s and s.get("val") is True:
                done = s["@set"].strip("`")
        if step is not None:
            out.append((_intents(branch["@do"]), (step, done)))
    return out


def step_of(intents: list[str], steps: list[tuple[list[str], Step]]) -> Step | None:
    """The step a locked branch counts as: the first learned branch whose last act is the
    locked branch's last act (a template fits its filled labels), else the first that has
    that act at all."""
    if not intents:
        return None
    last = intents[-1]
    for acts, step in steps:
        if acts and fits(acts[-1], last):
            return step
    for acts, step in steps:
        if any(fits(a, last) for a in acts):
            return step
    return None


def inner(lock: Lock) -> dict[str, Any]:
    """The base's own statement: for a carrier from an earlier synthesis, the one it carries."""
    note = lock.statement.get("note", "")
    if isinstance(note, str) and note.startswith(KEPT):
        body = lock.statement.get("@do")
        if isinstance(body, list) and body and isinstance(body[-1], dict):
            return body[-1]
    return lock.statement


def _yield_to(fork: list[dict[str, Any]], carrier: dict[str, Any]) -> None:
    """Learned branches of the step a locked branch counts as are not eligible where the
    locked branch is: the locked behaviour takes precedence (teacher forcing too)."""
    step = next(s["val"] for s in carrier["@do"] if s.get("@set") == "`step`")
    if "if" not in carrier or step.startswith("`locked "):
        return
    for b in fork:
        if any(s.get("@set") == "`step`" and s.get("val") == step for s in b.get("@do", [])):
            unless = ["!", carrier["if"]]
            b["if"] = unless if b.get("if", True) is True else ["&&", b["if"], unless]


def _branch(lock: Lock, steps: list[tuple[list[str], Step]]) -> dict[str, Any]:
    """The learned fork's branch that carries a locked base branch. A carrier from an
    earlier synthesis keeps its note and guard, so synthesizing again changes nothing."""
    stmt = inner(lock)
    if stmt is not lock.statement:
        note, guard = lock.statement["note"], lock.statement.get("if")
    else:
        guards = [*lock.guards, *([stmt["if"]] if "if" in stmt else [])]
        note, guard = KEPT + lock.pointer, _conj(guards) if guards else None
    step, done = step_of(_intents(stmt), steps) or (f"locked {note[len(KEPT):]}", None)
    # the step it counts as, for the shared tail that moves it into last_act (emit.py)
    body: list[dict[str, Any]] = [{"@set": "`step`", "val": f"`{step}`"}]
    if done is not None:
        body.append({"@set": f"`{done}`", "val": True})
    body.append(stmt)
    out: dict[str, Any] = {"note": note}
    if guard is not None:
        out["if"] = guard
    out["@do"] = body
    return out


def _statement(lock: Lock) -> dict[str, Any]:
    if not lock.guards:
        return lock.statement
    return {"if": _conj(list(lock.guards)), "@do": [lock.statement]}


def keep_locked(doc: dict[str, Any], base: dict[str, Any], locks: list[Lock]
                ) -> tuple[dict[str, Any], list[str]]:
    """``doc`` (as ``emit_document`` writes it) with ``locks`` of ``base`` kept; and warnings."""
    out = copy.deepcopy(doc)
    warnings: list[str] = []
    main = out["main"]["@do"]
    at = rules_at(out)
    fork = main[at]["@fork"]
    steps = learned_steps(fork)
    branches = [_branch(x, steps) for x in locks if x.branch]
    statements = [_statement(x) for x in locks if not x.branch]
    for x in locks:
        if x.branch and "if" not in x.statement and not x.guards:
            warnings.append(f"the locked branch at {x.pointer} has no guard: it is always "
                            "chosen, and no learned branch ever runs")
    kept: list[Any] = [inner(x) for x in locks]
    comps = base.get("components") or {}
    names = {t for t in _tokens(kept) if t in comps}
    todo = list(names)
    while todo:
        for t in _tokens(comps[todo.pop()]):
            if t in comps and t not in names:
                names.add(t)
                todo.append(t)
    kept += [comps[n] for n in sorted(names)]
    base_fluents = base.get("fluents") or {}
    used = {t for t in _tokens(kept) if t in base_fluents}
    utility = [r for r in base.get("utility") or [] if used & set(_tokens(r))]
    used |= {t for t in _tokens(utility) if t in base_fluents}
    clash = sorted(used & set(out["fluents"]))
    if clash:
        raise ValidationError([Issue(x.pointer, f"The locked statement uses {', '.join(clash)}, "
                                     "which the synthesized policy defines for itself.",
                                     "rename it in the base", "lock_clash")
                               for x in locks if clash[0] in set(_tokens(inner(x)))]
                              or [Issue("/fluents", f"{clash[0]} is a name synthesis uses.",
                                        "rename it in the base", "lock_clash")])
    out["fluents"].update({n: base_fluents[n] for n in sorted(used)})
    if utility:
        out["utility"] = [*out.get("utility", []), *utility]
    intents = out.setdefault("intents", {})
    for label in sorted({t for t in _tokens(kept)} & set(base.get("intents") or {})):
        have = intents.setdefault(label, [])
        have.extend(e for e in base["intents"][label] if e not in have)
    if names:
        out["components"] = {n: comps[n] for n in sorted(names)}
    for carrier in branches:
        _yield_to(fork, carrier)
    fork[:0] = branches
    main[at:at] = statements
    out["description"] = (f"{out.get('description', '')} It keeps {len(locks)} locked "
                          f"statement(s) of {base.get('name', 'the base policy')!r}; the "
                          "locked branches come first in the main fork.").strip()
    return out, warnings
