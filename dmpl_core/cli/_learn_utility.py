"""`dmpl learn-utility`'s work (``learn_utility`` registers the command)."""

from __future__ import annotations

import argparse
import copy
import importlib.util
import json
import os
import sys
from collections.abc import Callable, Mapping
from typing import Any

from dmpl_core.errors import DmplError, Issue, ValidationError
from dmpl_core.learning import LearnedUtility, learn_utility, trajectory_pairs, utility_of_rules
from dmpl_core.learning._format import dumps_readable

Situation = Mapping[str, Any]


def run(args: argparse.Namespace) -> int:
    """Learn, write DOC2 (and the report and plot); 0 on success, 1 on bad input."""
    try:
        learned = _learn(args)
    except DmplError as exc:
        _print_error(exc)
        return 1
    _print_summary(learned)
    return 0


def _learn(args: argparse.Namespace) -> LearnedUtility:
    if args.plot and importlib.util.find_spec("matplotlib") is None:
        # Fail before writing anything rather than after learning.
        raise DmplError("--plot needs matplotlib, an optional extra: pip install matplotlib")
    doc = _read_json(args.doc)
    if not isinstance(doc, dict) or doc.get("dmpl") != "1.0":
        raise ValidationError(
            [Issue("", f'{args.doc} is not a policy document (an object with "dmpl": "1.0")')]
        )
    _validate(doc)
    pairs, where = _document_pairs(doc)
    if args.trajectories:
        more, more_where = trajectory_pairs(
            _read_json(args.trajectories),
            dense=args.dense,
            prefix=f"{os.path.basename(args.trajectories)}#",
        )
        pairs += more
        where += more_where
    if not pairs:
        source = "the trajectories give no pairs" if args.trajectories else "no --trajectories"
        raise ValidationError(
            [
                Issue(
                    "/preferences",
                    f"nothing to learn from: {args.doc} has no preferences and {source}",
                    suggestion='add {"prefer": situation, "over": situation} pairs or '
                    "--trajectories FILE",
                    code="no_preferences",
                )
            ]
        )
    existing = doc.get("utility") or []
    base = None if args.ignore_existing or not existing else _base_utility(doc)
    learned = learn_utility(
        pairs,
        locations=where,
        max_fluents=args.max_fluents,
        knots=args.knots,
        smoothness=args.smoothness,
        base_utility=base,
        seed=args.seed,
    )
    out = copy.deepcopy(doc)
    if existing or learned.rules:
        out["utility"] = [*existing, *learned.rules]
    _write(args.output, dumps_readable(out) + "\n")
    if args.report:
        _write(args.report, dumps_readable(learned.to_json()) + "\n")
    if args.plot:
        learned.plot(args.plot)
    return learned


def _document_pairs(
    doc: dict[str, Any],
) -> tuple[list[tuple[Situation, Situation]], list[tuple[str, str]]]:
    prefs = doc.get("preferences", [])
    if not isinstance(prefs, list):
        raise ValidationError([Issue("/preferences", "preferences must be a list")])
    pairs: list[tuple[Situation, Situation]] = []
    where: list[tuple[str, str]] = []
    for i, pref in enumerate(prefs):
        ptr = f"/preferences/{i}"
        if not isinstance(pref, dict) or set(pref) != {"prefer", "over"}:
            raise ValidationError(
                [Issue(ptr, 'a preference is {"prefer": situation, "over": situation}')]
            )
        pairs.append((pref["prefer"], pref["over"]))
        where.append((f"{ptr}/prefer", f"{ptr}/over"))
    return pairs, where


def _base_utility(doc: dict[str, Any]) -> Callable[[Situation], float]:
    """The document's own rules, so that the learned rules add to them."""
    rules = doc["utility"]
    if all(isinstance(r, dict) and "fluent" in r for r in rules):
        return lambda s: utility_of_rules(rules, s)
    import dmpl_core

    # Condition rules need the interpreter's utility_of (core API contract); fetched by name so
    # that a core without it fails here with a clear message rather than at import.
    utility_of = getattr(dmpl_core, "utility_of", None)
    if utility_of is None:
        raise DmplError(
            "DOC has condition rules, which need dmpl_core.utility_of; use --ignore-existing"
        )
    program = dmpl_core.load_program({**doc, "preferences": []})

    def base(situation: Situation) -> float:
        value = utility_of(program, dict(situation))
        return 0.0 if value is None else float(value)

    return base


def _validate(doc: dict[str, Any]) -> None:
    from dmpl_core import validate

    report = validate(doc)
    if not report.valid:
        raise ValidationError(report.errors)


def _read_json(path: str) -> Any:
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as exc:
        raise DmplError(f"cannot read {path}: {exc.strerror or exc}") from exc
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise DmplError(f"{path}:{exc.lineno}:{exc.colno}: not JSON: {exc.msg}") from exc


def _write(path: str, text: str) -> None:
    try:
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
    except OSError as exc:
        raise DmplError(f"cannot write {path}: {exc.strerror or exc}") from exc


def _print_summary(learned: LearnedUtility) -> None:
    order = ", ".join(learned.pursuit_order) or "(none)"
    print(f"pursuit order: {order}")
    print("step  added                 violated  of pairs")
    for v in learned.violations:
        added = v["added"] or "-"
        print(
            f"{v['fluents']:>4}  {added:<20}  {v['violated']:>8}  {v['pairs']:>8}"
            f"  ({100 * v['fraction']:.1f}%)"
        )
    for w in learned.warnings:
        print(f"warning: {w.pointer or '/'}: {w.message}", file=sys.stderr)


def _print_error(exc: DmplError) -> None:
    if isinstance(exc, ValidationError):
        for issue in exc.issues:
            hint = f" ({issue.suggestion})" if issue.suggestion else ""
            print(f"error: {issue.pointer or '/'}: {issue.message}{hint}", file=sys.stderr)
    else:
        print(f"error: {exc}", file=sys.stderr)
