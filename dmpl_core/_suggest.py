"""Near-miss suggestions for misspelt keys and names."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def fold(name: str) -> str:
    """The spelling-insensitive form: case-folded, ``-`` read as ``_``."""
    return name.casefold().replace("-", "_")


def same_but_spelling(name: str, candidates: Iterable[str]) -> str | None:
    """A candidate equal to ``name`` up to case and ``-`` versus ``_``."""
    folded = fold(name)
    for cand in candidates:
        if cand != name and fold(cand) == folded:
            return cand
    return None


def near_miss(name: str, candidates: Iterable[str], cutoff: float = 0.7) -> str | None:
    """The closest candidate: first by case and hyphen, then by edit similarity."""
    pool = [c for c in candidates if c != name]
    hit = same_but_spelling(name, pool)
    if hit is not None:
        return hit
    if not name:
        return None
    close = difflib.get_close_matches(name, pool, n=1, cutoff=cutoff)
    if close:
        return close[0]
    # case-insensitive similarity catches "WRONG-COUNTR" against "Wrong-Counter"
    folded = {fold(c): c for c in pool}
    close = difflib.get_close_matches(fold(name), list(folded), n=1, cutoff=cutoff)
    return folded[close[0]] if close else None


def did_you_mean(suggestion: str | None) -> str:
    """A sentence ending a message, or nothing."""
    return f' Did you mean "{suggestion}"?' if suggestion is not None else ""
