"""The two metrics of issue 5: teacher-forced next-action accuracy and free-run
alignment, for any replayer (a DMPL policy, the N-gram baseline, ...)."""

from __future__ import annotations

from collections.abc import Sequence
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


def summarize(entries: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Accuracy = correct / scored turns over all transcripts; alignment = mean of
    the per-transcript normalised scores (transcripts with no labelled act are left out)."""
    n_scored = sum(len(e["teacher_forced"]) for e in entries)
    correct = sum(e["correct"] for e in entries)
    aligns = [e["alignment"] for e in entries if e["alignment"] is not None]
    return {
        "accuracy": correct / n_scored if n_scored else 0.0,
        "alignment": sum(aligns) / len(aligns) if aligns else 0.0,
        "n_scored": n_scored,
        "n_transcripts": len(entries),
    }


def evaluate(replayer: Replayer, transcripts: Sequence[Transcript]) -> dict[str, Any]:
    """The report ``{"transcripts": [...], "summary": {...}}`` of the issue."""
    entries = [
        score_transcript(t, replayer.teacher_forced(t), replayer.free_run(t)) for t in transcripts
    ]
    return {"transcripts": entries, "summary": summarize(entries)}
