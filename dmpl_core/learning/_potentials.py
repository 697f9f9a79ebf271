"""Piecewise-linear potentials: knots, interpolation weights and evaluation (§6.1)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dmpl_core.errors import DmplRuntimeError, Issue, ValidationError


def numeric_value(value: Any) -> float | None:
    """The number a fluent value stands for (booleans as 0/1), or None if it is not a finite number."""
    if isinstance(value, bool):
        return 1.0 if value else 0.0
    if isinstance(value, int | float) and math.isfinite(value):
        return float(value)
    return None


def choose_knots(values: Sequence[float], knots: int) -> list[float]:
    """Knots over the observed range: the distinct values when few, else an evenly spaced, rounded grid."""
    distinct = sorted(set(values))
    if len(distinct) > 1:
        # Values within a billionth of the range are one knot (1e-300 next to 0, say).
        close = (distinct[-1] - distinct[0]) * 1e-9
        distinct = [x for i, x in enumerate(distinct) if i == 0 or x - distinct[i - 1] > close]
    if len(distinct) <= knots:
        return distinct
    lo, hi = distinct[0], distinct[-1]
    step = (hi - lo) / (knots - 1)
    # Two significant digits of the step are enough to keep knots distinct and readable.
    decimals = max(0, 1 - math.floor(math.log10(step)))
    scale = 10.0**decimals
    # The ends are rounded outwards so that every observed value stays inside the range.
    lo_r = round(math.floor(lo * scale) / scale, decimals)
    hi_r = round(math.ceil(hi * scale) / scale, decimals)
    step = (hi_r - lo_r) / (knots - 1)
    grid = [lo_r] + [round(lo_r + k * step, decimals) for k in range(1, knots - 1)] + [hi_r]
    out: list[float] = []
    for x in grid:
        if not out or x > out[-1]:
            out.append(float(x))
    return out


def weights(knots: Sequence[float], value: float) -> list[tuple[int, float]]:
    """Interpolation weights of ``value`` on ``knots``, clamped to the end knots."""
    if value <= knots[0]:
        return [(0, 1.0)]
    last = len(knots) - 1
    if value >= knots[last]:
        return [(last, 1.0)]
    k = int(np.searchsorted(np.asarray(knots), value, side="right")) - 1
    t = (value - knots[k]) / (knots[k + 1] - knots[k])
    return [(k, 1.0 - t), (k + 1, t)]


def interpolate(points: Sequence[Sequence[float]], value: float) -> float:
    """The piecewise-linear function through ``points`` at ``value`` (end values outside)."""
    xs = [float(p[0]) for p in points]
    return sum(w * float(points[k][1]) for k, w in weights(xs, value))


def weight_matrix(knots: Sequence[float], values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row i holds the interpolation weights of ``values[i]``; NaN (absent) gives a zero row."""
    xs = np.asarray(knots, dtype=float)
    out = np.zeros((len(values), len(xs)))
    present = ~np.isnan(values)
    if len(xs) == 1:
        out[present, 0] = 1.0
        return out
    v = np.clip(values[present], xs[0], xs[-1])
    k = np.clip(np.searchsorted(xs, v, side="right") - 1, 0, len(xs) - 2)
    t = (v - xs[k]) / (xs[k + 1] - xs[k])
    rows = np.flatnonzero(present)
    out[rows, k] = 1.0 - t
    out[rows, k + 1] += t
    return out


def check_points(points: Any, pointer: str) -> list[tuple[float, float]]:
    """The points of a fluent rule, or a ValidationError saying where they are malformed."""
    if not isinstance(points, list) or not points:
        raise ValidationError(
            [Issue(pointer, "points must be a non-empty list of [x, u] pairs", code="bad_points")]
        )
    out: list[tuple[float, float]] = []
    for j, p in enumerate(points):
        ok = isinstance(p, list) and len(p) == 2
        x = numeric_value(p[0]) if ok and not isinstance(p[0], bool) else None
        u = numeric_value(p[1]) if ok and not isinstance(p[1], bool) else None
        if x is None or u is None:
            raise ValidationError(
                [
                    Issue(
                        f"{pointer}/{j}",
                        "a point must be [x, u] with two numbers",
                        code="bad_points",
                    )
                ]
            )
        if out and x <= out[-1][0]:
            raise ValidationError(
                [
                    Issue(
                        f"{pointer}/{j}",
                        f"x = {x:g} does not increase (previous x = {out[-1][0]:g})",
                        suggestion="list the points in increasing order of x",
                        code="bad_points",
                    )
                ]
            )
        out.append((x, u))
    return out


def utility_of_rules(rules: Sequence[Mapping[str, Any]], situation: Mapping[str, Any]) -> float:
    """Sum of the ``{"fluent", "points"}`` rules at ``situation`` (§6.1).

    A missing or null fluent adds 0; a value that is not a number or boolean is a type_error.
    """
    total = 0.0
    for i, rule in enumerate(rules):
        name = rule.get("fluent") if isinstance(rule, Mapping) else None
        if not isinstance(name, str):
            raise ValidationError(
                [
                    Issue(
                        f"/{i}",
                        'only {"fluent", "points"} rules can be evaluated without the interpreter',
                        suggestion="use dmpl_core.utility_of for a whole program",
                        code="unsupported_rule",
                    )
                ]
            )
        points = check_points(rule.get("points"), f"/{i}/points")
        value = situation.get(name)
        if value is None:
            continue
        x = numeric_value(value)
        if x is None:
            raise DmplRuntimeError(
                "type_error",
                f"fluent {name!r} is {type(value).__name__}, a utility rule needs a number or boolean",
                f"/{i}",
            )
        total += interpolate(points, x)
    return total
