"""The threshold choice reads the labelled graph's contexts with each threshold's readings
instead of parsing the relabelled transcripts again: the same contexts, the same choice."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from dmpl_core import load_program
from dmpl_core.nlu import DEFAULT_THRESHOLD
from dmpl_core.synthesis import Options, load_transcripts, synthesize
from dmpl_core.synthesis._backoff import context_steps, loo_hits
from dmpl_core.synthesis._log import read_log
from dmpl_core.synthesis._reading import (
    THRESHOLDS,
    Readings,
    Rows,
    readings,
    relabelled,
    unlabelled_rows,
)
from dmpl_core.synthesis._reread import reread_sites, reread_steps
from dmpl_core.synthesis.andor import build_graph
from dmpl_core.synthesis.emit import MAX_EXAMPLES
from dmpl_core.synthesis.simulate import simulate
from dmpl_core.synthesis.transcripts import Transcript

from ._paths import per_transcript


def _relabelled(ts: list[Transcript], per: Rows, read: Readings,
                threshold: float) -> list[Transcript]:
    return [relabelled(t, rows, r, threshold) for t, rows, r in zip(ts, per, read, strict=True)]


def _with_custom(ts: list[Transcript]) -> list[Transcript]:
    """Each transcript's first unlabelled user turn marked ``custom``: a turn the NLU does not
    read but the labelled graph gives a pseudo-intent."""
    out = []
    for t in ts:
        turns = list(t.turns)
        for i, turn in enumerate(turns):
            if turn.speaker == "user" and not turn.intent:
                turns[i] = replace(turn, intent="custom")
                break
        out.append(replace(t, turns=tuple(turns)))
    return out


def _sets(data_dir: Path) -> list[list[Transcript]]:
    star = load_transcripts([data_dir / "star" / "train"])
    return [star, _with_custom(star)]


def _old_choice(ts: list[Transcript]) -> tuple[float, list[Transcript], dict[str, int]]:
    """The choice as it was made before: a parse graph of the relabelled transcripts for
    every threshold."""
    labelled = build_graph(ts)
    per = unlabelled_rows(ts)
    capped = readings(per, cap=MAX_EXAMPLES)  # read as the document's NLU will
    per_labelled = context_steps(labelled)
    best, hits = None, {}
    for threshold in THRESHOLDS:
        read = _relabelled(ts, per, capped, threshold)
        n = loo_hits(context_steps(build_graph(read, pseudo_intents=False)), per_labelled)
        hits[f"{threshold:g}"] = n
        key = (-n, abs(threshold - DEFAULT_THRESHOLD), threshold)
        if best is None or key < best:
            best = key
    assert best is not None
    # the search reads with every example of the other folds
    return best[2], _relabelled(ts, per, readings(per), best[2]), hits


def _same_choice(ts: list[Transcript]) -> None:
    log = read_log(ts)
    threshold, read, hits = _old_choice(ts)
    assert (log.threshold, log.threshold_hits) == (threshold, hits)
    assert per_transcript(log.graph) == per_transcript(build_graph(read, pseudo_intents=False))
    assert per_transcript(log.labelled) == per_transcript(build_graph(ts))


@pytest.mark.parametrize("which", [0, 1])
def test_reread_contexts_are_the_relabelled_parse(data_dir: Path, which: int) -> None:
    ts = _sets(data_dir)[which]
    labelled = build_graph(ts)
    per = unlabelled_rows(ts)
    read = readings(per)
    sites = reread_sites(ts, labelled, per)
    assert any(sites)
    for threshold in (0.0, *THRESHOLDS, 1.0):
        parsed = context_steps(build_graph(_relabelled(ts, per, read, threshold),
                                           pseudo_intents=False))
        assert reread_steps(context_steps(labelled), sites, read, threshold,
                            labelled.events) == parsed


@pytest.mark.parametrize("which", [0, 1])
def test_the_choice_is_the_one_made_by_parsing_every_threshold(data_dir: Path,
                                                               which: int) -> None:
    _same_choice(_sets(data_dir)[which])


def test_the_threshold_is_chosen_with_the_documents_examples() -> None:
    # a large log says the same words again and again: the other folds then hold the very
    # text and read it perfectly, whatever the threshold; the document keeps a label's first
    # examples only, and the threshold is chosen by how that NLU reads
    texts = [f"what is the weather like in town number {k}" for k in range(30)]
    per = [[(0, "user.query", texts[k % 30])] for k in range(60)]
    full = [r for rows in readings(per) for r in rows]
    capped = [r for rows in readings(per, cap=5) for r in rows]
    assert all(label == "user.query" and score >= 0.999 for label, score in full)
    assert sum(score < 0.999 for _, score in capped) > sum(score < 0.999 for _, score in full)


def test_the_same_on_a_simulated_log_with_events(data_dir: Path) -> None:
    # users simulated against a policy learned from STAR: backend events, repeated paths
    star = load_transcripts([data_dir / "star" / "train"])
    learned = synthesize(star, seed=0, options=Options(iterations=60, chains=1)).document
    ts = list(simulate(load_program(learned), 40, seed=1))
    assert any(x.speaker == "event" for t in ts for x in t.turns)
    _same_choice(ts)
