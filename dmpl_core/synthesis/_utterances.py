"""The most typical system utterance for each action label of a set of transcripts."""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence

from dmpl_core.synthesis.transcripts import Transcript

_WORD = re.compile(r"[a-z0-9']+")


def _words(text: str) -> frozenset[str]:
    return frozenset(_WORD.findall(text.lower()))


def _similarity(a: frozenset[str], b: frozenset[str]) -> float:
    return len(a & b) / len(a | b) if a or b else 1.0


def typical(texts: Sequence[str]) -> str:
    """The medoid of ``texts``: the one with the highest summed word overlap (Jaccard) with
    all of them, each counted as often as it was said. A text said most often wins among
    equals, then the first said: so "It will be Cloudy all day on Friday…" stands for the
    forecasts that share most of its words, not for the one that happened to come first."""
    counts = Counter(texts)
    order = list(counts)
    words = {t: _words(t) for t in order}

    def score(t: str) -> tuple[float, int, int]:
        total = sum(n * _similarity(words[t], words[u]) for u, n in counts.items())
        return (total, counts[t], -order.index(t))

    return max(order, key=score)


def typical_texts(transcripts: Sequence[Transcript]) -> dict[str, str]:
    """Action label → its most typical utterance, over every labelled system turn that has
    text. Labels never said with text (STAR's ``query``) are absent."""
    said: dict[str, list[str]] = {}
    for t in transcripts:
        for turn in t.turns:
            if turn.speaker == "system" and turn.labelled and turn.intent and turn.text:
                said.setdefault(turn.intent, []).append(turn.text.strip())
    return {label: typical(texts) for label, texts in said.items() if texts}
