"""Ranking pursuit (dissertation §4.3.3, §5.1.1): greedy fluent selection by ranking violations."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dmpl_core.errors import DmplError, Issue, ValidationError

from ._diagnostics import cycles, describe, indistinguishable
from ._dictionary import Dictionary, Pair, build_dictionary, check_pairs
from ._fit import Design, fit, margins, rounded
from ._potentials import choose_knots, weight_matrix
from ._result import LearnedUtility

# A pair is ordered only if the preferred side is strictly better, beyond float noise.
_TOL = 1e-9


def learn_utility(
    preferences: Sequence[tuple[Mapping[str, Any], Mapping[str, Any]]],
    *,
    candidate_fluents: Sequence[str] | None = None,
    max_fluents: int | None = None,
    knots: int = 6,
    smoothness: float = 1.0,
    c: float = 10.0,
    min_gain: float = 0.005,
    max_pairs: int = 5000,
    base_utility: Callable[[Mapping[str, Any]], float] | None = None,
    locations: Sequence[tuple[str, str]] | None = None,
    seed: int = 0,
) -> LearnedUtility:
    """Learn ``{"fluent", "points"}`` utility rules from (preferred, other) situation pairs.

    ``knots``: most knots per potential; ``smoothness``: weight of the curvature penalty;
    ``c``: cost of a unit of slack (eq. 4.2); ``min_gain``: pursuit stops when the best
    candidate removes fewer than this fraction of the pairs' violations (at least one pair);
    ``max_pairs``: above this many pairs a seeded sample is used; ``base_utility``: a fixed
    utility the learned rules are added to (e.g. a program's own rules); ``locations``: where
    each pair's two situations come from, for messages (default ``/p/0`` and ``/p/1``).
    """
    _check_settings(knots, smoothness, c, min_gain, max_pairs, max_fluents)
    if locations is None:
        n = len(preferences) if isinstance(preferences, Sequence) else 0
        locations = [(f"/{p}/0", f"/{p}/1") for p in range(n)]
    pairs = check_pairs(preferences, locations)
    warnings: list[Issue] = []
    if len(pairs) > max_pairs:
        keep = np.sort(np.random.default_rng(seed).choice(len(pairs), max_pairs, replace=False))
        warnings.append(
            Issue(
                "",
                f"{len(pairs)} preference pairs; learning from a seeded sample of {max_pairs}",
                suggestion="raise max_pairs, or use sparse trajectories",
                code="subsampled_pairs",
                severity="warning",
            )
        )
        pairs = [pairs[int(p)] for p in keep]
        locations = [locations[int(p)] for p in keep]
    base_diff = _base_diff(pairs, locations, base_utility)

    dictionary = build_dictionary(pairs, locations, candidate_fluents)
    warnings += dictionary.warnings
    warnings += indistinguishable(dictionary, len(pairs), locations)[1]
    warnings += cycles(pairs, locations)
    if not dictionary.names:
        warnings.append(
            Issue(
                "",
                "no fluent of the situations is usable (numeric or boolean and varying)",
                code="no_usable_fluents",
                severity="warning",
            )
        )
    designs = {name: _design(dictionary, name, knots) for name in dictionary.names}
    settings = {
        "knots": knots,
        "smoothness": smoothness,
        "c": c,
        "min_gain": min_gain,
        "max_fluents": max_fluents,
    }
    chosen, potentials, curve = _pursue(
        designs, base_diff, smoothness, c, min_gain, max_fluents, len(pairs)
    )
    rules = [_rule(designs[name], potentials[name]) for name in chosen]
    final = margins(potentials, [designs[n] for n in chosen], base_diff)
    violated = [int(p) for p in np.flatnonzero(final <= _TOL)]
    if violated:
        warnings.append(
            Issue(
                locations[violated[0]][0],
                f"the learned utility leaves {len(violated)} of {len(pairs)} preference pair(s) "
                f"unordered: {describe(locations, violated)}",
                code="violated_preferences",
                severity="warning",
            )
        )
    return LearnedUtility(rules, chosen, curve, warnings, len(pairs), settings)


def _base_diff(
    pairs: Sequence[Pair],
    locations: Sequence[tuple[str, str]],
    base_utility: Callable[[Mapping[str, Any]], float] | None,
) -> NDArray[np.float64]:
    if base_utility is None:
        return np.zeros(len(pairs))
    out = np.zeros(len(pairs))
    for p, (a, b) in enumerate(pairs):
        for side, s in ((0, a), (1, b)):
            try:
                value = float(base_utility(s))
            except DmplError as exc:
                raise ValidationError(
                    [Issue(locations[p][side], f"the base utility fails here: {exc}")]
                ) from exc
            out[p] += value if side == 0 else -value
    return out


def _pursue(
    designs: Mapping[str, Design],
    base_diff: NDArray[np.float64],
    smoothness: float,
    c: float,
    min_gain: float,
    max_fluents: int | None,
    n_pairs: int,
) -> tuple[list[str], dict[str, NDArray[np.float64]], list[dict[str, Any]]]:
    chosen: list[str] = []
    potentials: dict[str, NDArray[np.float64]] = {}
    current = int(np.count_nonzero(base_diff <= _TOL))
    curve = [_step(0, None, current, n_pairs, {})]
    need = max(1, math.ceil(min_gain * n_pairs))
    limit = len(designs) if max_fluents is None else min(max_fluents, len(designs))
    while len(chosen) < limit and current > 0:
        scores: dict[str, tuple[int, float, dict[str, NDArray[np.float64]]]] = {}
        for name in designs:
            if name in chosen:
                continue
            trial = [designs[n] for n in [*chosen, name]]
            result = fit(trial, base_diff, smoothness, c)
            pots = rounded(result, trial)
            count = int(np.count_nonzero(margins(pots, trial, base_diff) <= _TOL))
            scores[name] = (count, result.objective, pots)
        # Fewest violations first; the LP's energy breaks ties, then the name.
        best = min(scores, key=lambda n: (scores[n][0], scores[n][1], n))
        count, _, pots = scores[best]
        if current - count < need:
            break
        chosen.append(best)
        potentials = pots
        current = count
        curve.append(_step(len(chosen), best, count, n_pairs, {n: s[0] for n, s in scores.items()}))
    return chosen, potentials, curve


def _step(
    k: int, added: str | None, violated: int, n_pairs: int, candidates: dict[str, int]
) -> dict[str, Any]:
    return {
        "fluents": k,
        "added": added,
        "violated": violated,
        "pairs": n_pairs,
        "fraction": round(violated / n_pairs, 4),
        "candidates": dict(sorted(candidates.items())),
    }


def _design(dictionary: Dictionary, name: str, knots: int) -> Design:
    b, w = dictionary.better[name], dictionary.worse[name]
    both = np.concatenate([b, w])
    xs = choose_knots([float(x) for x in both[~np.isnan(both)]], knots)
    diff = weight_matrix(xs, b) - weight_matrix(xs, w)
    return Design(name, xs, diff, dictionary.always_present(name))


def _rule(design: Design, u: NDArray[np.float64]) -> dict[str, Any]:
    return {
        "fluent": design.name,
        "points": [[_number(x), _number(float(v))] for x, v in zip(design.knots, u, strict=True)],
    }


def _number(x: float) -> int | float:
    return int(x) if x.is_integer() and abs(x) < 2**53 else x


def _check_settings(
    knots: int,
    smoothness: float,
    c: float,
    min_gain: float,
    max_pairs: int,
    max_fluents: int | None,
) -> None:
    problems: list[Issue] = []
    if not isinstance(knots, int) or knots < 2:
        problems.append(Issue("", "knots must be an integer of at least 2"))
    if not (math.isfinite(smoothness) and smoothness >= 0):
        problems.append(Issue("", "smoothness must be a finite number >= 0"))
    if not (math.isfinite(c) and c > 0):
        problems.append(Issue("", "c must be a finite number > 0"))
    if not (0 <= min_gain < 1):
        problems.append(Issue("", "min_gain must be in [0, 1)"))
    if not isinstance(max_pairs, int) or max_pairs < 1:
        problems.append(Issue("", "max_pairs must be a positive integer"))
    if max_fluents is not None and (not isinstance(max_fluents, int) or max_fluents < 0):
        problems.append(Issue("", "max_fluents must be a non-negative integer"))
    if problems:
        raise ValidationError(problems)


__all__ = ["Pair", "learn_utility"]
