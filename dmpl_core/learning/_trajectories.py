"""Preference pairs from ordered situations: later situations are preferred."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from dmpl_core.errors import Issue, ValidationError

Situation = Mapping[str, Any]


def trajectory_pairs(
    trajectories: Any, dense: bool = False, prefix: str = ""
) -> tuple[list[tuple[Situation, Situation]], list[tuple[str, str]]]:
    """The pairs and, for each, the pointers of its two situations (``prefix/t/i``)."""
    if not _is_list(trajectories):
        raise ValidationError(
            [Issue(prefix, "trajectories must be a list of trajectories (lists of situations)")]
        )
    pairs: list[tuple[Situation, Situation]] = []
    where: list[tuple[str, str]] = []
    for t, trajectory in enumerate(trajectories):
        if not _is_list(trajectory):
            raise ValidationError(
                [Issue(f"{prefix}/{t}", "a trajectory must be a list of situations in time order")]
            )
        for i, situation in enumerate(trajectory):
            if not isinstance(situation, Mapping):
                raise ValidationError(
                    [Issue(f"{prefix}/{t}/{i}", "a situation must be an object of fluent values")]
                )
        n = len(trajectory)
        if n < 2:
            continue
        index = [(j, i) for j in range(1, n) for i in range(j)] if dense else [(n - 1, 0)]
        for j, i in index:
            pairs.append((trajectory[j], trajectory[i]))
            where.append((f"{prefix}/{t}/{j}", f"{prefix}/{t}/{i}"))
    return pairs, where


def preferences_from_trajectories(
    trajectories: Sequence[Sequence[Situation]], dense: bool = False
) -> list[tuple[Situation, Situation]]:
    """(preferred, other) pairs: sparse = last over first, dense = every later over every earlier."""
    return trajectory_pairs(trajectories, dense)[0]


def _is_list(value: Any) -> bool:
    return isinstance(value, Sequence) and not isinstance(value, str | bytes)
