"""The NLU hook (§7.1): text normalisation, the classifier interface, and the default classifier.

The default :class:`ExampleClassifier` learns from a document's ``intents`` table (intent label →
example utterances). An utterance equal to an example after :func:`normalize_text` gets that
intent with confidence 1. Anything else is compared with every example by TF-IDF cosine
similarity (character 2–4-grams within word boundaries, which tolerate typos, blended with whole
words) and gets the intent of its nearest example when the similarity reaches the threshold.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Protocol, runtime_checkable

from dmpl_core.errors import DmplError, Issue, ValidationError

DEFAULT_THRESHOLD = 0.3
"""Similarity (0..1) an utterance needs to be given its nearest example's intent."""

CHAR_WEIGHT = 0.8
"""Share of the character n-gram similarity in the blend; whole words have the rest."""

NEAREST_WEIGHT = 0.5
"""Share of the nearest example in an intent's score; the intent's centroid has the rest."""

CACHED_UTTERANCES = 4096
"""Distinct utterances (after normalisation) whose classification a classifier keeps."""

_TIE_DECIMALS = 12  # scores equal to this many decimals are ties, broken by label order


def normalize_text(s: str) -> str:
    """Trim, case-fold and collapse inner whitespace (§7.1): ``"  Hi\\tTHERE "`` → ``"hi there"``."""
    return " ".join(s.split()).casefold()


@runtime_checkable
class Nlu(Protocol):
    """Anything that can name the intent of an utterance; replaceable per session (§7.1)."""

    def classify(self, text: str) -> tuple[str | None, float]:
        """The intent of ``text`` (``None`` when not confident) and a confidence in 0..1."""
        ...


@dataclass(frozen=True)
class Reading:
    """What the NLU made of one utterance, for the trace a writer debugs with.

    ``intent`` is the intent taken (``None`` when not confident enough) with its
    ``confidence``; ``best`` the nearest intent even when below the threshold; the
    ``runner_up`` is the next best intent and its score (``None`` without a second intent).
    """

    intent: str | None
    confidence: float
    best: str | None = None
    runner_up: str | None = None
    runner_up_confidence: float = 0.0
    exact: bool = False
    threshold: float | None = None

    def to_json(self) -> dict[str, object]:
        return {
            "intent": self.intent, "confidence": self.confidence, "best": self.best,
            "runner_up": None if self.runner_up is None else {
                "intent": self.runner_up, "confidence": self.runner_up_confidence},
            "exact": self.exact, "threshold": self.threshold,
        }


def read_with(nlu: object, text: str) -> Reading:
    """``nlu``'s :class:`Reading` of ``text``: its ``understand`` when it has one, else its
    ``classify`` (a replacement NLU, §7.1, need only classify: it then has no runner-up)."""
    understand = getattr(nlu, "understand", None)
    if callable(understand):
        reading = understand(text)
        if isinstance(reading, Reading):
            return reading
    intent, confidence = nlu.classify(text)  # type: ignore[attr-defined]
    return Reading(intent, float(confidence), intent)


def _escape(token: str) -> str:
    return token.replace("~", "~0").replace("/", "~1")


def _type_name(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a true/false value"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def intent_issues(intents: object, pointer: str = "/intents") -> list[Issue]:
    """Every problem with an ``intents`` table, located by JSON Pointer (errors and warnings).

    Errors: not an object, an empty label, examples that are not a list of strings.
    Warnings (the classifier still builds): an empty example (skipped), the same example (after
    normalisation) under two intents (the label that sorts first wins it).
    """
    if not isinstance(intents, Mapping):
        return [Issue(pointer, f"The intents table must be an object mapping each intent to a list "
                      f"of example sentences, but it is {_type_name(intents)}.",
                      suggestion='{"answer.yes": ["yes", "sure"]}', code="type")]
    issues: list[Issue] = []
    seen: dict[str, str] = {}
    for label in sorted(intents, key=str):
        examples = intents[label]
        where = f"{pointer}/{_escape(str(label))}"
        if not isinstance(label, str) or not label.strip():
            issues.append(Issue(where, f"An intent needs a name made of text, not {label!r}.",
                                code="empty"))
            continue
        if not isinstance(examples, list):
            issues.append(Issue(where, f'The examples of intent "{label}" must be a list of '
                                f"sentences, but they are {_type_name(examples)}.",
                                suggestion=f'"{label}": ["first example", "second example"]',
                                code="type"))
            continue
        for i, example in enumerate(examples):
            at = f"{where}/{i}"
            if not isinstance(example, str):
                issues.append(Issue(at, f'Example {i + 1} of intent "{label}" must be text, but it '
                                    f"is {_type_name(example)}.",
                                    suggestion=f'"{json.dumps(example, default=str)}"',
                                    code="type"))
                continue
            norm = normalize_text(example)
            if not norm:
                issues.append(Issue(at, f'Example {i + 1} of intent "{label}" is empty, so it '
                                    "can never match anything.",
                                    suggestion="Remove it or write a sentence a user might say.",
                                    code="empty_example", severity="warning"))
            elif seen.get(norm, label) != label:
                issues.append(Issue(at, f'"{example}" is an example of both "{seen[norm]}" and '
                                    f'"{label}"; it will be read as "{seen[norm]}".',
                                    suggestion="Keep it under one intent only.",
                                    code="duplicate_example", severity="warning"))
            else:
                seen.setdefault(norm, label)
    return issues


def intents_from_document(doc: object) -> dict[str, list[str]]:
    """The ``intents`` table of a policy document (``{}`` for a bare statement or none).

    Raises :class:`ValidationError` when the table is malformed.
    """
    if not isinstance(doc, Mapping) or "dmpl" not in doc or "intents" not in doc:
        return {}
    table = doc["intents"]
    errors = [i for i in intent_issues(table) if i.severity == "error"]
    if errors:
        raise ValidationError(errors)
    return {label: list(examples) for label, examples in table.items()}


class ExampleClassifier:
    """The default NLU: nearest example by TF-IDF similarity, exact matches first.

    Deterministic and independent of the order of the table: labels are kept in sorted order,
    and among equal scores the label that sorts first wins. Building needs numpy (imported
    only when there is at least one example), not scikit-learn: see ``_nlu_index``.
    """

    def __init__(self, intents: Mapping[str, Sequence[str]],
                 threshold: float = DEFAULT_THRESHOLD, embedding_weight: float = 0.0,
                 char_weight: float = CHAR_WEIGHT, nearest_weight: float = NEAREST_WEIGHT) -> None:
        self.threshold = _checked(intents, threshold)
        self.embedding_weight = _checked_weight(embedding_weight)
        self.char_weight = _checked_weight(char_weight, "character weight")
        self.nearest_weight = _checked_weight(nearest_weight, "nearest-example weight")
        self.labels: tuple[str, ...] = tuple(sorted(intents))
        self._exact: dict[str, str] = {}
        # An example written under several intents (a log's "yes" or "hello", read as
        # different pseudo-intents) is no certain reading: its owners past the first.
        self._shared: dict[str, list[str]] = {}
        texts: list[str] = []
        owners: list[int] = []
        for index, label in enumerate(self.labels):
            for example in dict.fromkeys(normalize_text(e) for e in intents[label]):
                if not example:
                    continue
                owner = self._exact.setdefault(example, label)
                if owner != label:
                    self._shared.setdefault(example, []).append(label)
                texts.append(example)
                owners.append(index)
        # Intents with no examples (a backend's events) are never read from words: they are
        # no one's nearest intent nor runner-up.
        self._silent = sorted(set(range(len(self.labels))) - set(owners))
        self._index: Any = None
        if texts:
            from dmpl_core._nlu_index import ExampleIndex

            self._index = ExampleIndex(texts, owners, len(self.labels), self.char_weight,
                                       self.nearest_weight)
        # The optional sentence-embedding channel (docs/nlu.md "Embeddings"): imported only
        # when asked for, since loading the model costs a chat server 0.3 s and 160 MiB.
        self._embedded: Any = None
        if texts and self.embedding_weight > 0.0:
            from dmpl_core.nlu_embedding import EmbeddingScorer

            self._embedded = EmbeddingScorer(texts, owners, len(self.labels),
                                             self.nearest_weight)
        # People repeat themselves ("yes", "no", "hi"), and scoring is most of a short
        # turn's time; a built classifier never changes, so its answers can be kept.
        self._nearest = lru_cache(maxsize=CACHED_UTTERANCES)(self._nearest_uncached)

    def scores(self, text: str) -> dict[str, float]:
        """Every intent's similarity to ``text`` (its best example), for traces and tuning."""
        norm = self._normalized(text)
        if self._index is None or not norm:
            return dict.fromkeys(self.labels, 0.0)
        values = self._label_scores(norm)
        return {label: round(float(v), _TIE_DECIMALS) for label, v in zip(self.labels, values,
                                                                          strict=True)}

    def classify(self, text: str) -> tuple[str | None, float]:
        """``(intent, 1.0)`` for an exact example (``1 / k`` for one that ``k`` intents
        share; the intent is the one that sorts first); else the nearest intent if it clears
        the threshold, or ``(None, best score)``."""
        norm = self._normalized(text)
        exact = self._exact.get(norm)
        if exact is not None:
            return exact, self._exact_confidence(norm)
        if self._index is None or not norm:
            return None, 0.0
        intent, score, _best, _second = self._nearest(norm)
        return intent, score

    def understand(self, text: str) -> Reading:
        """:meth:`classify` with what a trace shows besides: the nearest intent even below
        the threshold, and the runner-up with its score (from the same, cached, scoring; an
        exact example is not scored, so it has none)."""
        norm = self._normalized(text)
        exact = self._exact.get(norm)
        if exact is not None:
            # An example word for word is certain, unless other intents have it too (then
            # they share the certainty, and the next of them is the runner-up); it is not
            # scored (the fast path classify takes).
            shared = self._shared.get(norm)
            confidence = self._exact_confidence(norm)
            return Reading(exact, confidence, exact, None if shared is None else shared[0],
                           0.0 if shared is None else confidence, True, self.threshold)
        if self._index is None or not norm:
            return Reading(None, 0.0, threshold=self.threshold)
        intent, score, best, second = self._nearest(norm)
        return Reading(intent, score, best[0], second[0], second[1], False, self.threshold)

    def _exact_confidence(self, norm: str) -> float:
        shared = self._shared.get(norm)
        return 1.0 if shared is None else 1.0 / (1 + len(shared))

    def _nearest_uncached(self, norm: str) -> tuple[str | None, float, tuple[str, float],
                                                     tuple[str | None, float]]:
        """(intent or None, its score, the best (label, score), the second (label, score))."""
        values = self._label_scores(norm).round(_TIE_DECIMALS)
        candidates = len(values) - len(self._silent)
        if self._silent:
            values[self._silent] = -1.0
        best = int(values.argmax())  # first maximum: the label that sorts first
        score = min(1.0, max(0.0, float(values[best])))
        second: tuple[str | None, float] = (None, 0.0)
        if candidates > 1:
            rest = values.copy()
            rest[best] = -1.0
            j = int(rest.argmax())
            second = (self.labels[j], min(1.0, max(0.0, float(rest[j]))))
        top = (self.labels[best], score)
        if score >= self.threshold and score > 0.0:
            return self.labels[best], score, top, second
        return None, score, top, second

    def _label_scores(self, norm: str) -> Any:
        """The TF-IDF scores, blended with the embedding channel's when there is one."""
        values = self._index.label_scores(norm)
        if self._embedded is not None:
            w = self.embedding_weight
            values = (1.0 - w) * values + w * self._embedded.label_scores(norm)
        return values

    @staticmethod
    def _normalized(text: object) -> str:
        if not isinstance(text, str):
            raise DmplError(f"NLU input must be text, not {_type_name(text)}")
        return normalize_text(text)


def _checked(intents: object, threshold: object) -> float:
    """The threshold as a float, after checking it and the table; raises on bad input."""
    if (isinstance(threshold, bool) or not isinstance(threshold, int | float)
            or not 0.0 <= threshold <= 1.0):
        raise DmplError(f"NLU threshold must be a number from 0 to 1, not {threshold!r}")
    errors = [i for i in intent_issues(intents, pointer="") if i.severity == "error"]
    if errors:
        raise ValidationError(errors)
    return float(threshold)


def _checked_weight(weight: object, what: str = "embedding weight") -> float:
    if isinstance(weight, bool) or not isinstance(weight, int | float) or not 0.0 <= weight <= 1.0:
        raise DmplError(f"NLU {what} must be a number from 0 to 1, not {weight!r}")
    return float(weight)


@lru_cache(maxsize=16)
def _cached(frozen: str, threshold: float, embedding_weight: float) -> ExampleClassifier:
    return ExampleClassifier(json.loads(frozen), threshold, embedding_weight)


def classifier_for(intents: Mapping[str, Sequence[str]],
                   threshold: float = DEFAULT_THRESHOLD,
                   embedding_weight: float = 0.0) -> ExampleClassifier:
    """A shared classifier for this table: sessions of the same program build it only once.

    Safe to share because a built classifier never changes.
    """
    value = _checked(intents, threshold)
    return _cached(json.dumps(intents, sort_keys=True), value, _checked_weight(embedding_weight))


EMBEDDINGS_ENV = "DMPL_NLU_EMBEDDINGS"
"""``1`` lets programs read with the embedding channel their documents ask for
(``"nlu": {"embedding": w}``), ``0`` forbids it; unset: the library's default (below)."""

_embeddings_allowed: bool | None = None


def allow_embeddings(allowed: bool | None) -> None:
    """Set, for this process, whether documents' ``nlu.embedding`` is honoured (``None``:
    back to the default). A chat server calls it with its setting (off unless configured),
    so that no turn of it loads the model unless its operator chose so."""
    global _embeddings_allowed
    _embeddings_allowed = allowed


def embeddings_allowed() -> bool:
    """Whether a program's classifier uses the embedding weight its document sets: the
    process's choice (``allow_embeddings``), else ``DMPL_NLU_EMBEDDINGS``, else yes when
    the ``embeddings`` extra is installed. Without it a document's weight is ignored (the
    character and word channels read alone), so a policy stays usable everywhere."""
    import os

    if _embeddings_allowed is not None:
        wanted = _embeddings_allowed
    else:
        raw = os.environ.get(EMBEDDINGS_ENV, "").strip().lower()
        wanted = raw not in ("0", "false", "no", "off")
    if not wanted:
        return False
    from dmpl_core.nlu_embedding import available

    return available()
