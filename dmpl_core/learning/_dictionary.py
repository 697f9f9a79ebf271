"""The dictionary of variables: which fluents of the situations can carry a potential."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dmpl_core.errors import Issue, ValidationError

from ._potentials import numeric_value

Pair = tuple[Mapping[str, Any], Mapping[str, Any]]


def escape(name: str) -> str:
    """A fluent name as one JSON Pointer token (RFC 6901)."""
    return name.replace("~", "~0").replace("/", "~1")


@dataclass
class Dictionary:
    """Numeric columns of the usable fluents over the pairs: ``better[f][p]`` and ``worse[f][p]``.

    NaN marks a fluent absent (missing or null) from that side of pair ``p``.
    """

    names: list[str]
    better: dict[str, NDArray[np.float64]]
    worse: dict[str, NDArray[np.float64]]
    warnings: list[Issue] = field(default_factory=list)

    def always_present(self, name: str) -> bool:
        return not (np.isnan(self.better[name]).any() or np.isnan(self.worse[name]).any())


def default_locations(preferences: Any) -> list[tuple[str, str]]:
    """Pointers into the list of pairs: ``/p/prefer``, ``/p/over`` or ``/p/0``, ``/p/1``."""
    if not isinstance(preferences, Sequence) or isinstance(preferences, str | bytes):
        return []
    return [
        (f"/{p}/prefer", f"/{p}/over") if isinstance(pair, Mapping) else (f"/{p}/0", f"/{p}/1")
        for p, pair in enumerate(preferences)
    ]


def check_pairs(preferences: Any, locations: Sequence[tuple[str, str]]) -> list[Pair]:
    """The preference pairs, or a ValidationError naming the first malformed one."""
    if not isinstance(preferences, Sequence) or isinstance(preferences, str | bytes):
        raise ValidationError([Issue("", "preferences must be a list of (preferred, other) pairs")])
    if not preferences:
        raise ValidationError(
            [
                Issue(
                    "",
                    "there are no preferences to learn from",
                    suggestion="give pairs of situations, or trajectories of at least two situations",
                    code="no_preferences",
                )
            ]
        )
    out: list[Pair] = []
    for p, pair in enumerate(preferences):
        if isinstance(pair, Mapping) and set(pair) == {"prefer", "over"}:
            pair = (pair["prefer"], pair["over"])
        if not isinstance(pair, Sequence) or isinstance(pair, str | bytes) or len(pair) != 2:
            where = locations[p][0].rsplit("/", 1)[0] if locations[p][0] else ""
            raise ValidationError(
                [
                    Issue(
                        where,
                        'a preference must be (preferred, other) or {"prefer": ..., "over": ...}',
                    )
                ]
            )
        for side in (0, 1):
            if not isinstance(pair[side], Mapping):
                raise ValidationError(
                    [Issue(locations[p][side], "a situation must be an object of fluent values")]
                )
            bad = [k for k in pair[side] if not isinstance(k, str)]
            if bad:
                raise ValidationError(
                    [Issue(locations[p][side], f"fluent names must be strings, not {bad[0]!r}")]
                )
        out.append((pair[0], pair[1]))
    return out


def build_dictionary(
    pairs: Sequence[Pair],
    locations: Sequence[tuple[str, str]],
    candidate_fluents: Sequence[str] | None,
) -> Dictionary:
    """Every fluent of the situations (or of ``candidate_fluents``) as numbers; report the unusable."""
    seen: list[str] = sorted({k for pair in pairs for side in pair for k in side})
    warnings: list[Issue] = []
    if candidate_fluents is None:
        names = seen
    else:
        names = []
        for name in dict.fromkeys(candidate_fluents):
            if name in seen:
                names.append(name)
            else:
                warnings.append(
                    Issue(
                        "",
                        f"candidate fluent {name!r} appears in no situation",
                        code="unknown_fluent",
                        severity="warning",
                    )
                )
    better: dict[str, NDArray[np.float64]] = {}
    worse: dict[str, NDArray[np.float64]] = {}
    usable: list[str] = []
    for name in names:
        columns = _columns(pairs, locations, name)
        if isinstance(columns, Issue):
            warnings.append(columns)
            continue
        b, w = columns
        if np.isnan(b).all() and np.isnan(w).all():
            warnings.append(
                Issue(
                    "",
                    f"fluent {name!r} is null in every situation; it is left out",
                    code="constant_fluent",
                    severity="warning",
                )
            )
            continue
        if _never_varies(b, w):
            value = b[~np.isnan(b)][0]
            warnings.append(
                Issue(
                    "",
                    f"fluent {name!r} never varies (always {value:g}); it cannot rank situations",
                    code="constant_fluent",
                    severity="warning",
                )
            )
            continue
        usable.append(name)
        better[name], worse[name] = b, w
    return Dictionary(usable, better, worse, warnings)


def _columns(
    pairs: Sequence[Pair], locations: Sequence[tuple[str, str]], name: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | Issue:
    cols = np.full((2, len(pairs)), np.nan)
    for p, pair in enumerate(pairs):
        for side in (0, 1):
            raw = pair[side].get(name)
            if raw is None:
                continue
            x = numeric_value(raw)
            if x is None:
                return Issue(
                    f"{locations[p][side]}/{escape(name)}",
                    f"fluent {name!r} has a {type(raw).__name__} value ({_short(raw)}); "
                    "only numbers and booleans get a potential, so it is left out",
                    suggestion="encode it as booleans or numbers (e.g. one fluent per category)",
                    code="non_numeric_fluent",
                    severity="warning",
                )
            cols[side, p] = x
    return cols[0], cols[1]


def _never_varies(better: NDArray[np.float64], worse: NDArray[np.float64]) -> bool:
    both = np.concatenate([better, worse])
    present = both[~np.isnan(both)]
    # A fluent absent from some situations varies: absence adds 0 to the utility (§6.1).
    return bool(len(present) == len(both) and np.all(present == present[0]))


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
