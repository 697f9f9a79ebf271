"""A fitted TF-IDF index over example utterances, queried without sklearn's per-call overhead.

Imported only when a classifier with examples is built (scikit-learn takes a while to load).
scikit-learn fits the vocabulary and the idf weights; a query is then vectorised with the
fitted analyzer and scored with plain numpy, which is many times faster per call than
``TfidfVectorizer.transform`` on one short string.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import sparse
from sklearn.feature_extraction.text import TfidfVectorizer, strip_accents_unicode

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

_PUNCTUATION = re.compile(r"[^\w\s]+")


def _clean(text: str) -> str:
    """Lower case, no accents, punctuation as spaces: "Cake, I guess!" and "cake i guess" match."""
    return _PUNCTUATION.sub(" ", strip_accents_unicode(text.lower()))


class _Channel:
    """One vectoriser (characters or words) over the rows: examples, then label centroids."""

    def __init__(self, analyzer: Callable[[str], list[str]], vocabulary: dict[str, int],
                 idf: FloatArray, rows: Any, n_examples: int) -> None:
        self._analyze = analyzer
        self._vocabulary = vocabulary
        self._idf = idf
        # A feature no example has still counts in the query's norm, weighted like the rarest
        # feature, so words the examples never use lower the similarity instead of vanishing.
        self._unseen_idf = math.log(1.0 + n_examples) + 1.0
        csc = rows.tocsc()
        self._indptr: IntArray = csc.indptr.astype(np.int64)
        self._rows: IntArray = csc.indices.astype(np.int64)
        self._data: FloatArray = csc.data.astype(np.float64)
        self._n_rows = int(rows.shape[0])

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


def _with_centroids(matrix: Any, owners: IntArray, n_labels: int) -> Any:
    """Stack each label's unit-length mean example under the example rows."""
    n = matrix.shape[0]
    assign = sparse.csr_matrix((np.ones(n), (owners, np.arange(n))), shape=(n_labels, n))
    sums = sparse.csr_matrix(assign @ matrix)
    norms = np.sqrt(np.asarray(sums.multiply(sums).sum(axis=1)).ravel())
    norms[norms == 0.0] = 1.0
    centroids = sparse.diags(1.0 / norms) @ sums
    return sparse.vstack([matrix, centroids]).tocsr()


class ExampleIndex:
    """Examples grouped by label (``owners[i]`` is example ``i``'s label index)."""

    def __init__(self, texts: Sequence[str], owners: Sequence[int], n_labels: int,
                 char_weight: float, nearest_weight: float) -> None:
        self._owners: IntArray = np.asarray(owners, dtype=np.int64)
        self._n_examples = len(texts)
        self._n_labels = n_labels
        self._nearest_weight = nearest_weight
        self._channels: list[_Channel | None] = []
        for vec in (
            TfidfVectorizer(analyzer="char_wb", ngram_range=(2, 4), sublinear_tf=True,
                            preprocessor=_clean, dtype=np.float64),
            TfidfVectorizer(analyzer="word", ngram_range=(1, 1), sublinear_tf=True,
                            preprocessor=_clean, dtype=np.float64, token_pattern=r"(?u)\b\w+\b"),
        ):
            try:
                matrix = vec.fit_transform(texts)
            except ValueError:  # no example has a word in it: this channel has no vocabulary
                self._channels.append(None)
                continue
            rows = _with_centroids(matrix, self._owners, n_labels)
            self._channels.append(_Channel(vec.build_analyzer(), dict(vec.vocabulary_),
                                           np.asarray(vec.idf_, dtype=np.float64), rows,
                                           len(texts)))
        self._char_weight = char_weight if self._channels[1] is not None else 1.0

    def label_scores(self, text: str) -> FloatArray:
        """Each label's similarity to ``text`` in 0..1: its nearest example blended with its
        centroid, characters blended with words."""
        n_rows = self._n_examples + self._n_labels
        chars, words = (
            np.zeros(n_rows) if c is None else c.similarities(text) for c in self._channels
        )
        blend = self._char_weight * chars + (1.0 - self._char_weight) * words
        nearest = np.zeros(self._n_labels, dtype=np.float64)
        np.maximum.at(nearest, self._owners, blend[: self._n_examples])
        centroid = blend[self._n_examples:]
        scores: FloatArray = self._nearest_weight * nearest + (1.0 - self._nearest_weight) * centroid
        return scores
