"""Plan explanations: why a planning fork chose what it chose, in a writer's words."""

from __future__ import annotations

from typing import Any

from .program import Program, Stmt


def _describe_branch(b: dict[str, Any], program: Program) -> str:
    stmt = program.by_pointer.get(b["pointer"])
    note = stmt.source.get("note") if stmt is not None else None
    if isinstance(note, str) and note:
        return f"branch {b['index'] + 1} ({note})"
    acts = b.get("acts") or []
    if acts:
        first = acts[0]
        if isinstance(first, dict) and "intent" in first:
            first = first["intent"]
        return f"branch {b['index'] + 1} (says {_short(first)})"
    return f"branch {b['index'] + 1}"


def _short(v: Any) -> str:
    text = v if isinstance(v, str) else repr(v)
    return f"“{text[:40]}…”" if len(text) > 40 else f"“{text}”"


def _gain(b: dict[str, Any]) -> str:
    v = b["value"]
    if v == "-inf":
        return "fails" if b.get("outcome") == "error" else "reaches nothing"
    if isinstance(v, int | float):
        why = ", ".join(f"{g['delta']:+g} {g['rule']}" for g in b.get("gains") or [])
        why = f" ({why})" if why else ""
        if v > 0:
            return f"gains +{v:g}{why}"
        if v == 0:
            return "gains nothing"
        return f"loses {v:g}{why}"
    return str(v)


def _within(b: dict[str, Any]) -> str:
    p = b.get("passes")
    return f" within {p} pass{'es' if p != 1 else ''}" if isinstance(p, int) else ""


def explain(entry: dict[str, Any], program: Program) -> str:
    """One or two sentences for a plan-trace entry (see ``planning._plan_trace``)."""
    branches = entry["branches"]
    chosen = entry["chosen"]
    parts = []
    for b in branches:
        text = f"{_describe_branch(b, program)} {_gain(b)}{_within(b)}"
        if b.get("outcome") == "error" and b.get("error"):
            text += f" (error: {b['error']})"
        parts.append(text)
    considered = "; ".join(parts)
    if chosen is None:
        if entry.get("continuing") is not None:
            return f"Kept the current branch: no alternative does better. {considered}."
        return f"Nothing worth doing: no branch improves the situation. {considered}."
    win = next(b for b in branches if b["index"] == chosen)
    rivals = [b for b in branches if b["index"] != chosen and b["value"] == win["value"]]
    if entry.get("continuing") is not None:
        why = "it does strictly better than carrying on"
    elif not rivals:
        why = "it has the highest value"
    elif all(isinstance(r.get("passes"), int) and isinstance(win.get("passes"), int)
             and r["passes"] > win["passes"] for r in rivals):
        why = "it gets there in fewer passes than the others of equal value"
    elif win.get("handler") and not any(r.get("handler") for r in rivals):
        why = "it handles the user's input (tie-break)"
    else:
        why = "it comes first in the document (tie-break)"
    value = win.get("value")
    if (entry.get("idle") is False and entry.get("type") == "plan"
            and (not isinstance(value, int | float) or value <= 0)):
        why += ("; no branch improves the situation, but this fork runs its best one anyway "
                "(idle: false)")
    return f"Chose {_describe_branch(win, program)} because {why}: {considered}."


def _branch_name(fork: Stmt, index: int, program: Program) -> str:
    if 0 <= index < len(fork.children):
        return _describe_branch({"index": index, "pointer": fork.children[index].pointer}, program)
    return f"branch {index + 1}"


def explain_switch(entry: dict[str, Any], fork: Stmt, program: Program) -> str:
    """The reason for a re-plan that switched branches without weighing them (the ``switch``
    of a ``replan`` entry): both branches named, by note where they have one."""
    new = _branch_name(fork, entry["chosen"], program)
    old = _branch_name(fork, entry["recorded"], program)
    if entry.get("switch") == "first_eligible":
        return (f"Switched to {new}: it applies now, and this fork takes the first option that "
                f"applies, which comes before {old} (under way until then).")
    return f"Switched to {new} because it handles the user's input; {old} was under way."
