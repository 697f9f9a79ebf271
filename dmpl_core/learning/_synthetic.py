"""Generated trajectories ranked by a known utility, to check that learning recovers it."""

from __future__ import annotations

import math
import random
from collections.abc import Mapping
from typing import Any

# The known utility depends on three of the twelve fluents, each in its own way:
# a concave number, a boolean, and an integer with a peak inside its range.
RELEVANT = ("f03", "f07", "f11")


def true_utility(situation: Mapping[str, Any]) -> float:
    """The utility that orders the generated trajectories."""
    return (
        4.0 * math.sqrt(situation["f03"])
        + (3.0 if situation["f07"] else 0.0)
        - 0.5 * abs(situation["f11"] - 6)
    )


def situation(rng: random.Random, fluents: int = 12) -> dict[str, Any]:
    """One random situation: every third fluent boolean, every third an integer 0..10, the rest reals."""
    out: dict[str, Any] = {}
    for k in range(fluents):
        name = f"f{k:02d}"
        if k % 3 == 1:
            out[name] = rng.random() < 0.5
        elif k % 3 == 2:
            out[name] = rng.randint(0, 10)
        else:
            out[name] = round(rng.uniform(0.0, 4.0), 3)
    return out


def trajectories(
    rng: random.Random, count: int = 30, length: int = 10, fluents: int = 12
) -> list[list[dict[str, Any]]]:
    """``count`` trajectories of ``length`` random situations in increasing true utility."""
    return [
        sorted((situation(rng, fluents) for _ in range(length)), key=true_utility)
        for _ in range(count)
    ]
