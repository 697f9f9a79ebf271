"""Preferences no utility can satisfy: indistinguishable pairs, contradictions and cycles."""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from dmpl_core.errors import Issue

from ._dictionary import Dictionary, Pair

_SHOWN = 3


def describe(locations: Sequence[tuple[str, str]], pairs: Sequence[int]) -> str:
    """A short list of pairs as 'A over B', at most a few."""
    shown = [f"{locations[p][0] or '/'} over {locations[p][1] or '/'}" for p in pairs[:_SHOWN]]
    more = f" and {len(pairs) - _SHOWN} more" if len(pairs) > _SHOWN else ""
    return "; ".join(shown) + more


def indistinguishable(
    dictionary: Dictionary, n_pairs: int, locations: Sequence[tuple[str, str]]
) -> tuple[list[int], list[Issue]]:
    """Pairs whose two sides agree on every usable fluent: no utility over them can order them."""
    same = np.ones(n_pairs, dtype=bool)
    for name in dictionary.names:
        b, w = dictionary.better[name], dictionary.worse[name]
        same &= (b == w) | (np.isnan(b) & np.isnan(w))
    bad = [int(p) for p in np.flatnonzero(same)]
    if not bad or not dictionary.names:
        return bad, []
    issue = Issue(
        locations[bad[0]][0],
        f"{len(bad)} preference pair(s) compare situations that agree on every usable fluent, "
        f"so no utility can order them: {describe(locations, bad)}",
        suggestion="add a fluent that tells the two situations apart, or drop the pair",
        code="indistinguishable_pair",
        severity="warning",
    )
    return bad, [issue]


def cycles(pairs: Sequence[Pair], locations: Sequence[tuple[str, str]]) -> list[Issue]:
    """Situations preferred over themselves through a chain of pairs (a > b and b > a, ...)."""
    ids: dict[str, int] = {}
    edges: list[tuple[int, int]] = []
    for better, worse in pairs:
        a = ids.setdefault(_key(better), len(ids))
        b = ids.setdefault(_key(worse), len(ids))
        edges.append((a, b))
    n = len(ids)
    graph = coo_matrix(
        (np.ones(len(edges)), ([a for a, _ in edges], [b for _, b in edges])), shape=(n, n)
    )
    _, label = connected_components(graph, directed=True, connection="strong")
    sizes = np.bincount(label)
    issues: list[Issue] = []
    groups: dict[int, list[int]] = {}
    for p, (a, b) in enumerate(edges):
        if a != b and label[a] == label[b] and sizes[label[a]] > 1:
            groups.setdefault(int(label[a]), []).append(p)
    for members in groups.values():
        nodes = {edges[p][0] for p in members}
        kind = "contradictory" if len(nodes) == 2 else "cyclic"
        what = (
            "prefer two situations over each other"
            if kind == "contradictory"
            else f"form a cycle through {len(nodes)} situations"
        )
        issues.append(
            Issue(
                locations[members[0]][0],
                f"{len(members)} preference pair(s) {what}, so some must be violated: "
                f"{describe(locations, members)}",
                suggestion="check these pairs; the utility learned breaks the fewest it can",
                code=f"{kind}_preferences",
                severity="warning",
            )
        )
    return issues


def _key(situation: object) -> str:
    # Situations compare by their JSON value; 1 and 1.0 and true stay apart, as in JSON.
    return json.dumps(situation, sort_keys=True, default=repr)
