"""Ranking pursuit (dissertation §4.3.3, §5.1.1): greedy fluent selection by ranking violations."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dmpl_core.errors import DmplError, Issue, ValidationError

from ._diagnostics import cycles, describe, indistinguishable
from ._dictionary import Dictionary, Pair, build_dictionary, check_pairs, default_locations
from ._fit import Design, fit, margins, rounded
from ._potentials import choose_knots, weight_matrix
from ._result import LearnedUtility

# A pair is ordered only if the preferred side is strictly better, beyond float noise.
_TOL = 1e-9


@dataclass(frozen=True)
class _Settings:
    knots: int
    smoothness: float
    c: float
    min_gain: float
    max_fluents: int | None
    max_pairs: int
    screen_pairs: int

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def learn_utility(
    preferences: Sequence[Any],
    *,
    candidate_fluents: Sequence[str] | None = None,
    max_fluents: int | None = None,
    knots: int = 6,
    smoothness: float = 1.0,
    c: float = 10.0,
    min_gain: float = 0.005,
    max_pairs: int = 5000,
    screen_pairs: int = 1500,
    base_utility: Callable[[Mapping[str, Any]], float] | None = None,
    locations: Sequence[tuple[str, str]] | None = None,
    seed: int = 0,
) -> LearnedUtility:
    """Learn ``{"fluent", "points"}`` utility rules from situation pairs.

    A pair is ``(preferred, other)`` or ``{"prefer": preferred, "over": other}``.
    ``knots``: most knots per potential; ``smoothness``: weight of the curvature penalty;
    ``c``: cost of a unit of slack (eq. 4.2); ``min_gain``: pursuit stops when the best
    candidate removes fewer than this fraction of the pairs' violations (at least one pair);
    ``max_pairs``: above this many pairs a seeded sample is learned from; ``screen_pairs``:
    above this many, candidates are compared on a seeded sample (the chosen fit uses all);
    ``base_utility``: a fixed utility the learned rules add to (e.g. a program's own rules);
    ``locations``: where each pair's two situations come from, for messages.
    """
    settings = _Settings(knots, smoothness, c, min_gain, max_fluents, max_pairs, screen_pairs)
    _check_settings(settings)
    if locations is None:
        locations = default_locations(preferences)
    pairs = check_pairs(preferences, locations)
    rng = np.random.default_rng(seed)
    warnings: list[Issue] = []
    if len(pairs) > max_pairs:
        keep = np.sort(rng.choice(len(pairs), max_pairs, replace=False))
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
    chosen, potentials, curve = _pursue(designs, base_diff, settings, rng)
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
    return LearnedUtility(rules, chosen, curve, warnings, len(pairs), settings.to_json())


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
    settings: _Settings,
    rng: np.random.Generator,
) -> tuple[list[str], dict[str, NDArray[np.float64]], list[dict[str, Any]]]:
    n_pairs = len(base_diff)
    screen = _screening(designs, base_diff, settings.screen_pairs, rng)
    chosen: list[str] = []
    potentials: dict[str, NDArray[np.float64]] = {}
    current = int(np.count_nonzero(base_diff <= _TOL))
    curve = [_step(0, None, current, n_pairs, {}, None)]
    need = max(1, math.ceil(settings.min_gain * n_pairs))
    limit = len(designs)
    if settings.max_fluents is not None:
        limit = min(settings.max_fluents, limit)
    while len(chosen) < limit and current > 0:
        pool, pool_base = screen if screen is not None else (designs, base_diff)
        scores = {
            name: _score([pool[n] for n in [*chosen, name]], pool_base, settings)
            for name in designs
            if name not in chosen
        }
        # Fewest violations first; the LP's energy breaks ties, then the name.
        best = min(scores, key=lambda n: (scores[n][0], scores[n][1], n))
        count, _, pots = scores[best]
        if screen is not None:
            count, _, pots = _score([designs[n] for n in [*chosen, best]], base_diff, settings)
        if current - count < need:
            break
        chosen.append(best)
        potentials = pots
        current = count
        screened = None if screen is None else len(screen[1])
        candidates = {n: s[0] for n, s in scores.items()}
        curve.append(_step(len(chosen), best, count, n_pairs, candidates, screened))
    return chosen, potentials, curve


def _score(
    trial: Sequence[Design], base_diff: NDArray[np.float64], settings: _Settings
) -> tuple[int, float, dict[str, NDArray[np.float64]]]:
    """Violations left by the rounded joint fit of ``trial``, its LP objective, its potentials."""
    result = fit(trial, base_diff, settings.smoothness, settings.c)
    pots = rounded(result, trial)
    return int(np.count_nonzero(margins(pots, trial, base_diff) <= _TOL)), result.objective, pots


def _screening(
    designs: Mapping[str, Design],
    base_diff: NDArray[np.float64],
    screen_pairs: int,
    rng: np.random.Generator,
) -> tuple[dict[str, Design], NDArray[np.float64]] | None:
    """A seeded sample of the pairs on which candidates are compared, when there are many."""
    if len(base_diff) <= screen_pairs:
        return None
    keep = np.sort(rng.choice(len(base_diff), screen_pairs, replace=False))
    sample = {n: Design(n, d.knots, d.diff[keep], d.always_present) for n, d in designs.items()}
    return sample, base_diff[keep]


def _step(
    k: int,
    added: str | None,
    violated: int,
    n_pairs: int,
    candidates: dict[str, int],
    screened: int | None,
) -> dict[str, Any]:
    out: dict[str, Any] = {
        "fluents": k,
        "added": added,
        "violated": violated,
        "pairs": n_pairs,
        "fraction": round(violated / n_pairs, 4),
        "candidates": dict(sorted(candidates.items())),
    }
    if screened is not None:
        out["screened_pairs"] = screened  # the candidates' counts are over this sample
    return out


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


def _check_settings(s: _Settings) -> None:
    problems: list[str] = []
    if not isinstance(s.knots, int) or s.knots < 2:
        problems.append("knots must be an integer of at least 2")
    if not (math.isfinite(s.smoothness) and s.smoothness >= 0):
        problems.append("smoothness must be a finite number >= 0")
    if not (math.isfinite(s.c) and s.c > 0):
        problems.append("c must be a finite number > 0")
    if not (0 <= s.min_gain < 1):
        problems.append("min_gain must be in [0, 1)")
    for name in ("max_pairs", "screen_pairs"):
        value = getattr(s, name)
        if not isinstance(value, int) or value < 1:
            problems.append(f"{name} must be a positive integer")
    if s.max_fluents is not None and (not isinstance(s.max_fluents, int) or s.max_fluents < 0):
        problems.append("max_fluents must be a non-negative integer")
    if problems:
        raise ValidationError([Issue("", p, code="bad_setting") for p in problems])


__all__ = ["learn_utility"]
