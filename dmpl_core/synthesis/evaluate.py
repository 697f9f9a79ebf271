"""The two metrics of issue 5: teacher-forced next-action accuracy and free-run
alignment, for any replayer (a DMPL policy, the N-gram baseline, ...)."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from typing import Any, Protocol

from dmpl_core.synthesis.alignment import nw_score
from dmpl_core.synthesis.transcripts import Transcript

Prediction = tuple[int, str | None, str]  # (turn index, predicted intent, observed intent)


class Replayer(Protocol):
    """Something that can be replayed against transcripts."""

    def teacher_forced(self, t: Transcript) -> list[Prediction]: ...

    def free_run(self, t: Transcript) -> list[str | None]: ...


def observed_acts(t: Transcript) -> list[str]:
    """The labelled system intents of a transcript, in order."""
    return [x.intent for x in t.turns if x.speaker == "system" and x.labelled and x.intent]


def score_transcript(
    t: Transcript, predictions: Sequence[Prediction], emitted: Sequence[str | None]
) -> dict[str, Any]:
    """One transcript's entry of the report."""
    obs = observed_acts(t)
    return {
        "id": t.id,
        "teacher_forced": [{"index": i, "predicted": p, "actual": a} for i, p, a in predictions],
        "free_run": list(emitted),
        "correct": sum(1 for _, p, a in predictions if p == a),
        "alignment": nw_score(list(emitted), obs) / len(obs) if obs else None,
    }


def summarize(entries: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Accuracy = correct / scored turns over all transcripts; alignment = mean of
    the per-transcript normalised scores (transcripts with no labelled act are left out).
    ``entries`` may be a stream: only the sums are kept."""
    n_scored = correct = n = aligned = 0
    total = 0.0
    for e in entries:
        n += 1
        n_scored += len(e["teacher_forced"])
        correct += e["correct"]
        if e["alignment"] is not None:
            total += e["alignment"]
            aligned += 1
    return {
        "accuracy": correct / n_scored if n_scored else 0.0,
        "alignment": total / aligned if aligned else 0.0,
        "n_scored": n_scored,
        "n_transcripts": n,
    }


def _entries(replayer: Replayer, transcripts: Iterable[Transcript]) -> Iterator[dict[str, Any]]:
    for t in transcripts:
        yield score_transcript(t, replayer.teacher_forced(t), replayer.free_run(t))


def evaluate(replayer: Replayer, transcripts: Iterable[Transcript]) -> dict[str, Any]:
    """The report ``{"transcripts": [...], "summary": {...}}`` of the issue."""
    entries = list(_entries(replayer, transcripts))
    return {"transcripts": entries, "summary": summarize(entries)}


def evaluate_summary(replayer: Replayer, transcripts: Iterable[Transcript]) -> dict[str, Any]:
    """``evaluate(...)["summary"]`` without keeping the transcripts' entries (a large log)."""
    return summarize(_entries(replayer, transcripts))
