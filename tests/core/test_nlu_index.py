"""The numpy TF-IDF fit computes what scikit-learn's ``TfidfVectorizer`` fitted before.

The reference below is the index as it was built with scikit-learn and scipy (vocabulary,
idf, unit rows, label centroids); the fit in ``dmpl_core._nlu_index`` must give the same
vocabulary and idf, bit for bit the same example rows, centroids equal to rounding, and
the same scores (to the 12 decimals the classifier compares) on real utterances.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy import sparse
from sklearn.feature_extraction.text import TfidfVectorizer

from dmpl_core._nlu_index import ExampleIndex, _Channel, _clean, _Fitted, char_grams, words
from dmpl_core.nlu import CHAR_WEIGHT, NEAREST_WEIGHT, ExampleClassifier, intents_from_document

ROOT = Path(__file__).resolve().parents[2]
STAR = ROOT.parent / "shared" / "datasets" / "star-dev"


def _vectorizers() -> list[tuple[Any, Any]]:
    return [
        (char_grams, TfidfVectorizer(analyzer="char_wb", ngram_range=(2, 4), sublinear_tf=True,
                                     preprocessor=_clean, dtype=np.float64)),
        (words, TfidfVectorizer(analyzer="word", ngram_range=(1, 1), sublinear_tf=True,
                                preprocessor=_clean, dtype=np.float64,
                                token_pattern=r"(?u)\b\w+\b")),
    ]


def _reference_centroids(matrix: Any, owners: np.ndarray, n_labels: int) -> Any:
    """The label centroids as scipy computed them before."""
    n = matrix.shape[0]
    assign = sparse.csr_matrix((np.ones(n), (owners, np.arange(n))), shape=(n_labels, n))
    sums = sparse.csr_matrix(assign @ matrix)
    norms = np.sqrt(np.asarray(sums.multiply(sums).sum(axis=1)).ravel())
    norms[norms == 0.0] = 1.0
    centroids = sparse.diags(1.0 / norms) @ sums
    return sparse.vstack([matrix, centroids]).tocsr()


def _tables() -> list[tuple[str, dict[str, list[str]], list[str]]]:
    """(name, intents, queries): the bundled examples' tables and star-dev's labelled turns."""
    out = []
    for path in sorted((ROOT / "dmpl_core" / "examples").glob("*.json")):
        table = intents_from_document(json.loads(path.read_text()))
        if table:
            queries = [e for ex in table.values() for e in ex]
            queries += ["chocolate cake plz", "whats the planet", "nope!", "Ça va?", "?!"]
            out.append((path.stem, table, queries))
    for task in ("weather", "hotel_search", "trivia"):
        table: dict[str, list[str]] = {}
        queries: list[str] = []
        for path in sorted((STAR / task).glob("*/*.json")):
            for turn in json.loads(path.read_text())["turns"]:
                text, intent = turn.get("text"), turn.get("intent")
                if not isinstance(text, str):
                    continue
                queries.append(text)
                if isinstance(intent, str) and "train" in path.parts[-2]:
                    table.setdefault(intent, []).append(text)
        if table:
            out.append((task, table, queries[:400]))
    return out


TABLES = _tables()


@pytest.mark.parametrize(("name", "table", "queries"), TABLES, ids=[t[0] for t in TABLES])
def test_fit_matches_scikit_learn(name: str, table: dict[str, list[str]],
                                  queries: list[str]) -> None:
    clf = ExampleClassifier(table)
    texts = [t for label in clf.labels for t in dict.fromkeys(
        " ".join(e.split()).casefold() for e in table[label]) if t]
    owners = np.asarray([i for i, label in enumerate(clf.labels) for t in dict.fromkeys(
        " ".join(e.split()).casefold() for e in table[label]) if t])
    ours = ExampleIndex(texts, owners.tolist(), len(clf.labels), CHAR_WEIGHT, NEAREST_WEIGHT)
    reference = ExampleIndex(texts, owners.tolist(), len(clf.labels), CHAR_WEIGHT,
                             NEAREST_WEIGHT)
    channels = []
    for analyze, vec in _vectorizers():
        matrix = vec.fit_transform(texts)
        fitted = _Fitted(analyze, texts)
        assert fitted.vocabulary == {k: int(v) for k, v in vec.vocabulary_.items()}
        assert np.array_equal(fitted.idf, vec.idf_)
        for i, (cols, data) in enumerate(fitted.rows):  # bit for bit, in stored order
            lo, hi = matrix.indptr[i], matrix.indptr[i + 1]
            assert np.array_equal(cols, matrix.indices[lo:hi])
            assert np.array_equal(data, matrix.data[lo:hi])
        stacked = _reference_centroids(matrix, owners, len(clf.labels))
        rows = [(stacked.indices[stacked.indptr[i]:stacked.indptr[i + 1]].astype(np.int64),
                 stacked.data[stacked.indptr[i]:stacked.indptr[i + 1]])
                for i in range(stacked.shape[0])]
        channels.append(_Channel(vec.build_analyzer(), dict(vec.vocabulary_),
                                 np.asarray(vec.idf_), rows, len(texts)))
    reference._channels = channels  # type: ignore[assignment]
    for q in queries:
        norm = " ".join(q.split()).casefold()
        a, b = ours.label_scores(norm), reference.label_scores(norm)
        assert np.allclose(a, b, rtol=0, atol=1e-14), q
        assert np.array_equal(a.round(12), b.round(12)), q


def test_serving_a_classifier_never_loads_scikit_learn_or_scipy() -> None:
    code = (
        "import sys\n"
        "from dmpl_core.nlu import ExampleClassifier\n"
        "clf = ExampleClassifier({'greet': ['hi', 'hello there'], 'bye': ['goodbye']})\n"
        "assert clf.classify('helo') == ('greet', clf.classify('helo')[1])\n"
        "assert 'sklearn' not in sys.modules and 'scipy' not in sys.modules, 'loaded'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
