"""A TF-IDF index over example utterances, fitted and queried with plain numpy.

It computes what scikit-learn's ``TfidfVectorizer`` (character 2–4-grams within word
boundaries, ``char_wb``, and whole words; sublinear tf, smoothed idf, rows of unit length)
would, with the same analyzers and the same floating-point operations in the same order
(``tests/core/test_nlu_index.py`` compares the two), but without importing scikit-learn
and scipy: together about a second and 80 MiB that a chat server otherwise spends before
its first turn. A query is vectorised with the same analyzer and scored against the fitted
rows, which is many times faster per call than ``TfidfVectorizer.transform`` on one string.
"""

from __future__ import annotations

import itertools
import math
import re
import unicodedata
from collections import Counter
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

_PUNCTUATION = re.compile(r"[^\w\s]+")
_WHITE_SPACES = re.compile(r"\s\s+")
_WORD = re.compile(r"(?u)\b\w+\b")
_NGRAMS = (2, 4)


def _strip_accents(s: str) -> str:
    """scikit-learn's ``strip_accents_unicode``: NFKD, combining marks dropped."""
    if s.isascii():
        return s
    return "".join(c for c in unicodedata.normalize("NFKD", s) if not unicodedata.combining(c))


def _clean(text: str) -> str:
    """Lower case, no accents, punctuation as spaces: "Cake, I guess!" and "cake i guess" match."""
    return _PUNCTUATION.sub(" ", _strip_accents(text.lower()))


def char_grams(text: str) -> list[str]:
    """Character 2–4-grams of each word padded with a space (``analyzer="char_wb"``)."""
    out: list[str] = []
    append = out.append
    low, high = _NGRAMS
    for w in _WHITE_SPACES.sub(" ", _clean(text)).split():
        w = " " + w + " "
        w_len = len(w)
        for n in range(low, high + 1):
            offset = 0
            append(w[offset:offset + n])
            while offset + n < w_len:
                offset += 1
                append(w[offset:offset + n])
            if offset == 0:  # a word shorter than n is counted once
                break
    return out


def words(text: str) -> list[str]:
    """Whole words (``analyzer="word"``, ``token_pattern=r"(?u)\\b\\w+\\b"``)."""
    return _WORD.findall(_clean(text))


class _Fitted:
    """A vocabulary (term → column, columns in term order), its idf weights and the
    examples' unit rows, each row's entries in order of the terms' first appearance."""

    def __init__(self, analyze: Callable[[str], list[str]], texts: Sequence[str]) -> None:
        first: dict[str, int] = {}  # term → order of first appearance in the examples
        counted: list[dict[int, int]] = []
        for text in texts:
            # (a Counter keeps the terms in order of first appearance, and counts in C)
            counted.append({first.setdefault(term, len(first)): n
                            for term, n in Counter(analyze(text)).items()})
        if not first:
            raise ValueError("no example has a term")
        terms = sorted(first)
        column = np.empty(len(terms), dtype=np.int64)  # first-appearance order → column
        for col, term in enumerate(terms):
            column[first[term]] = col
        self.vocabulary = {term: col for col, term in enumerate(terms)}
        order = [sorted(counts) for counts in counted]  # a row's terms, as scikit-learn stores them
        flat_ids = np.asarray([k for o in order for k in o], dtype=np.int64)
        df = np.zeros(len(terms), dtype=np.float64)  # examples with the term (exact counts)
        df[column] = np.bincount(flat_ids, minlength=len(terms))
        n = len(texts)
        # idf = ln((1 + n) / (1 + df)) + 1, as scikit-learn computes it
        df += 1.0
        idf = np.full_like(df, fill_value=n + 1, dtype=np.float64)
        idf /= df
        np.log(idf, out=idf)
        idf += 1.0
        self.idf = idf
        # All rows at once, flat (row after row, each in first-appearance order, as
        # scikit-learn stores them): the elementwise steps are the same operations on the
        # same values, done in one call each instead of one per example.
        lengths = [len(o) for o in order]
        cols = column[flat_ids]
        data = np.fromiter((c[k] for c, o in zip(counted, order, strict=True) for k in o),
                           dtype=np.float64, count=len(flat_ids))
        np.log(data, data)  # sublinear tf: 1 + ln(tf)
        data += 1.0
        data *= idf[cols]
        # Each row's squares summed in order, as scikit-learn's l2 norm does; rows of zero
        # norm are left as they are.
        divisors: list[float] = []
        flat = data.tolist()
        at = 0
        for n_row in lengths:
            norm_sq = 0.0
            for v in flat[at:at + n_row]:
                norm_sq += v * v
            divisors.append(math.sqrt(norm_sq) if norm_sq != 0.0 else 1.0)
            at += n_row
        data /= np.repeat(np.asarray(divisors, dtype=np.float64), lengths)
        ends = list(itertools.accumulate(lengths))
        self.rows: list[tuple[IntArray, FloatArray]] = [
            (cols[end - n_row:end], data[end - n_row:end])
            for n_row, end in zip(lengths, ends, strict=True)]


class _Channel:
    """One vectoriser (characters or words) over the rows: examples, then label centroids."""

    def __init__(self, analyzer: Callable[[str], list[str]], vocabulary: dict[str, int],
                 idf: FloatArray, rows: list[tuple[IntArray, FloatArray]],
                 n_examples: int) -> None:
        self._analyze = analyzer
        self._vocabulary = vocabulary
        self._idf = idf
        # A feature no example has still counts in the query's norm, weighted like the rarest
        # feature, so words the examples never use lower the similarity instead of vanishing.
        self._unseen_idf = math.log(1.0 + n_examples) + 1.0
        # Column-major: a query gathers the stored entries of its own columns.
        n_cols = len(vocabulary)
        row_of = np.concatenate([np.full(len(c), i, dtype=np.int64)
                                 for i, (c, _) in enumerate(rows)])
        cols = np.concatenate([c for c, _ in rows])
        data = np.concatenate([d for _, d in rows])
        order = np.lexsort((row_of, cols))  # by column, rows ascending within a column
        self._indptr: IntArray = np.zeros(n_cols + 1, dtype=np.int64)
        np.cumsum(np.bincount(cols, minlength=n_cols), out=self._indptr[1:])
        self._rows: IntArray = row_of[order]
        self._data: FloatArray = data[order]
        self._n_rows = len(rows)

    def similarities(self, text: str) -> FloatArray:
        """Cosine similarity of ``text`` to every row (zeros when no feature is shared)."""
        cols: list[int] = []
        weights: list[float] = []
        norm_sq = 0.0
        for term, tf in Counter(self._analyze(text)).items():
            weight_tf = 1.0 + math.log(tf)  # sublinear tf, as the rows were fitted
            col = self._vocabulary.get(term)
            if col is None:
                norm_sq += (weight_tf * self._unseen_idf) ** 2
            else:
                w = weight_tf * float(self._idf[col])
                norm_sq += w * w
                cols.append(col)
                weights.append(w)
        if not cols:
            return np.zeros(self._n_rows, dtype=np.float64)
        # Gather the stored entries of all the query's columns at once: positions start..end of
        # each column, concatenated, then summed per row.
        col_arr = np.asarray(cols, dtype=np.int64)
        starts = self._indptr[col_arr]
        lengths = self._indptr[col_arr + 1] - starts
        shift = np.repeat(starts - (np.cumsum(lengths) - lengths), lengths)
        positions = shift + np.arange(int(lengths.sum()), dtype=np.int64)
        values = self._data[positions] * np.repeat(np.asarray(weights) / math.sqrt(norm_sq),
                                                   lengths)
        sums = np.bincount(self._rows[positions], weights=values, minlength=self._n_rows)
        return np.asarray(sums, dtype=np.float64)


def _with_centroids(rows: list[tuple[IntArray, FloatArray]], owners: IntArray,
                    n_labels: int, n_cols: int) -> list[tuple[IntArray, FloatArray]]:
    """The example rows followed by each label's unit-length mean example: the sum of its
    examples' rows (in example order), times the reciprocal of its norm."""
    sums = np.zeros((n_labels, n_cols), dtype=np.float64)
    if rows:  # (``add.at`` adds in index order: each sum in example order)
        label_of = np.repeat(owners, [len(c) for c, _ in rows])
        np.add.at(sums, (label_of, np.concatenate([c for c, _ in rows])),
                  np.concatenate([d for _, d in rows]))
    out = list(rows)
    for label in range(n_labels):
        cols = np.flatnonzero(sums[label])
        data = sums[label, cols]
        norm_sq = 0.0
        for v in data.tolist():
            norm_sq += v * v
        norm = math.sqrt(norm_sq) if norm_sq != 0.0 else 1.0
        out.append((cols.astype(np.int64), data * (1.0 / norm)))
    return out


class ExampleIndex:
    """Examples grouped by label (``owners[i]`` is example ``i``'s label index)."""

    def __init__(self, texts: Sequence[str], owners: Sequence[int], n_labels: int,
                 char_weight: float, nearest_weight: float) -> None:
        self._owners: IntArray = np.asarray(owners, dtype=np.int64)
        self._n_examples = len(texts)
        self._n_labels = n_labels
        self._nearest_weight = nearest_weight
        self._channels: list[_Channel | None] = []
        for analyze in (char_grams, words):
            try:
                fitted = _Fitted(analyze, texts)
            except ValueError:  # no example has a word in it: this channel has no vocabulary
                self._channels.append(None)
                continue
            rows = _with_centroids(fitted.rows, self._owners, n_labels, len(fitted.vocabulary))
            self._channels.append(_Channel(analyze, fitted.vocabulary, fitted.idf, rows,
                                           len(texts)))
        self._char_weight = char_weight if self._channels[1] is not None else 1.0

    def label_scores(self, text: str) -> FloatArray:
        """Each label's similarity to ``text`` in 0..1: its nearest example blended with its
        centroid, characters blended with words."""
        n_rows = self._n_examples + self._n_labels
        chars, whole = (
            np.zeros(n_rows) if c is None else c.similarities(text) for c in self._channels
        )
        blend = self._char_weight * chars + (1.0 - self._char_weight) * whole
        nearest = np.zeros(self._n_labels, dtype=np.float64)
        np.maximum.at(nearest, self._owners, blend[: self._n_examples])
        centroid = blend[self._n_examples:]
        scores: FloatArray = self._nearest_weight * nearest + (1.0 - self._nearest_weight) * centroid
        return scores
