"""The most typical system utterance for each action label of a set of transcripts."""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Mapping

_WORD = re.compile(r"[a-z0-9']+")


def _words(text: str) -> frozenset[str]:
    return frozenset(_WORD.findall(text.lower()))


def _similarity(a: frozenset[str], b: frozenset[str]) -> float:
    return len(a & b) / len(a | b) if a or b else 1.0


def typical(counts: Counter[str]) -> str:
    """The medoid of the texts ``counts`` counts (in the order first said): the one with the
    highest summed word overlap (Jaccard) with all of them, each counted as often as it was
    said. A text said most often wins among equals, then the first said: so "It will be
    Cloudy all day on Friday…" stands for the forecasts that share most of its words, not
    for the one that happened to come first."""
    order = list(counts)
    words = {t: _words(t) for t in order}
    rank = {t: i for i, t in enumerate(order)}

    def score(t: str) -> tuple[float, int, int]:
        total = sum(n * _similarity(words[t], words[u]) for u, n in counts.items())
        return (total, counts[t], -rank[t])

    return max(order, key=score)


def typical_texts(said: Mapping[str, Counter[str]]) -> dict[str, str]:
    """Action label → its most typical utterance, over every labelled system turn that has
    text (``said``: each label's utterances, as often as said; ``_log``). Labels never said
    with text (STAR's ``query``) are absent."""
    return {label: typical(texts) for label, texts in said.items() if texts}
