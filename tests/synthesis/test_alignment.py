from __future__ import annotations

from dmpl_core.synthesis.alignment import normalized_score, nw_align, nw_score


def test_scores_match_mismatch_gap() -> None:
    assert nw_score("abc", "abc") == 3
    assert nw_score("abc", "abd") == 0  # 1 + 1 - 2 (or two gaps)
    assert nw_score("ab", "abc") == 1  # two matches and a gap
    assert nw_score("", "abc") == -3
    assert nw_score("x", "y") == -2  # a mismatch costs as much as two gaps
    assert nw_score("abcd", "abxd") == 1


def test_alignment_pairs_agree_with_score() -> None:
    a, b = list("GATTACA"), list("GCATGCU")
    score, pairs = nw_align(a, b)
    assert score == nw_score(a, b)
    assert [x for x, _ in pairs if x is not None] == a
    assert [y for _, y in pairs if y is not None] == b
    recomputed = sum(-1 if x is None or y is None else (1 if x == y else -2) for x, y in pairs)
    assert recomputed == score


def test_normalized_score() -> None:
    assert normalized_score(["a", "b"], ["a", "b"]) == 1.0
    assert normalized_score([], ["a", "b"]) == -1.0
    assert normalized_score(["a"], []) == 0.0
