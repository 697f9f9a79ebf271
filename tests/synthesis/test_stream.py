"""A log read as a stream: synthesis keeps its distinct paths, not its transcripts, and learns
exactly what the transcripts one by one would teach."""

from __future__ import annotations

import gc
import json
import weakref
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest

from dmpl_core import load_program
from dmpl_core.cli._load import read_document
from dmpl_core.errors import DmplError, TranscriptError
from dmpl_core.synthesis import Options, TranscriptFiles, synthesize
from dmpl_core.synthesis._backoff import context_layers
from dmpl_core.synthesis._evidence import evidence
from dmpl_core.synthesis._log import read_log
from dmpl_core.synthesis._model import Compiled
from dmpl_core.synthesis._reading import readings, relabelled, unlabelled_rows
from dmpl_core.synthesis.andor import build_graph
from dmpl_core.synthesis.mcmc import _Problem, initial_rules
from dmpl_core.synthesis.simulate import simulate
from dmpl_core.synthesis.transcripts import Transcript

from ._paths import per_transcript

FAST = Options(iterations=40, chains=2)


@pytest.fixture(scope="module")
def log() -> list[Transcript]:
    # users simulated against the cake vendor, their turns unlabelled (read by the NLU) in
    # every other conversation; each conversation three times over, as a log repeats its
    # common paths
    some = []
    for k, t in enumerate(simulate(load_program(read_document("cake_vendor")), 20, seed=5)):
        if k % 2:
            t = replace(t, turns=tuple(replace(x, intent=None) if x.speaker == "user" else x
                                       for x in t.turns))
        some.append(t)
    return [replace(t, id=f"{t.id}-{r}") for r in range(3) for t in some]


class _Source:
    """Transcripts made anew on every pass, each watched: which are still alive."""

    def __init__(self, ts: list[Transcript]) -> None:
        self.data = [t.to_json() for t in ts]
        self.alive: list[weakref.ref[Transcript]] = []
        self.passes = 0

    def __iter__(self) -> Iterator[Transcript]:
        from dmpl_core.synthesis import transcript_from_json

        self.passes += 1
        for d in self.data:
            t = transcript_from_json(d, "log.json")
            self.alive.append(weakref.ref(t))
            yield t

    def held(self) -> int:
        gc.collect()
        return sum(r() is not None for r in self.alive)


def test_the_log_is_merged_by_path_and_keeps_every_transcript(log: list[Transcript]) -> None:
    got = read_log(log)
    assert len(got.graph.graphs) < len(log) // 2  # the paths, not the conversations
    assert sum(g.count for g in got.graph.graphs) == got.transcripts == len(log)
    assert [g.count for g in got.graph.graphs] == [g.count for g in got.labelled.graphs]
    # one by one, in the log's order, the same parse graphs as parsing each transcript
    assert per_transcript(got.labelled) == per_transcript(build_graph(log))
    per = unlabelled_rows(log)
    read = [relabelled(t, rows, r, got.threshold)
            for t, rows, r in zip(log, per, readings(per), strict=True)]
    plain = build_graph(read, pseudo_intents=False)
    assert per_transcript(got.graph) == per_transcript(plain)
    # and everything counted on the paths is what the transcripts count
    labelled = build_graph(log)
    assert context_layers(got.graph, got.labelled) == context_layers(plain, labelled)
    rules = initial_rules(got.graph)
    assert rules == initial_rules(plain)
    assert evidence(Compiled(got.graph), rules, got.labelled) == evidence(
        Compiled(plain), rules, labelled)
    merged, each = _Problem(got.graph, FAST), _Problem(plain, FAST)
    assert merged.weigh(rules) == pytest.approx(each.weigh(rules))


def test_no_transcript_is_held_while_the_search_runs(log: list[Transcript]) -> None:
    source = _Source(log)
    held: list[int] = []
    result = synthesize(source, seed=1, options=FAST, on_plan=lambda _n: held.append(source.held()))
    assert held == [0] and source.passes == 3
    assert result.report["transcripts"] == len(log)
    assert result.document == synthesize(log, seed=1, options=FAST).document


def test_a_one_shot_iterator_is_read_once_and_learns_the_same(log: list[Transcript]) -> None:
    once = synthesize(iter(log), seed=2, options=FAST)
    assert once.document == synthesize(log, seed=2, options=FAST).document


def test_files_are_read_again_on_every_pass(log: list[Transcript], tmp_path: Path) -> None:
    (tmp_path / "log.jsonl").write_text("".join(json.dumps(t.to_json()) + "\n" for t in log),
                                        encoding="utf-8")
    files = TranscriptFiles([tmp_path])
    assert [t.id for t in files] == [t.id for t in files] == [t.id for t in log]
    assert synthesize(files, seed=0, options=FAST).document == synthesize(
        log, seed=0, options=FAST).document


def test_a_log_that_changes_between_passes_is_an_error(log: list[Transcript]) -> None:
    class Shrinking(_Source):
        def __iter__(self) -> Iterator[Transcript]:
            yield from list(super().__iter__())[: len(self.data) - self.passes + 1]

    with pytest.raises(DmplError, match="changed while they were being learned from"):
        synthesize(Shrinking(log), seed=0, options=FAST)


def test_a_bad_file_stops_before_the_search(log: list[Transcript], tmp_path: Path) -> None:
    (tmp_path / "a.jsonl").write_text(json.dumps(log[0].to_json()) + "\n{oops\n",
                                      encoding="utf-8")
    searched: list[int] = []
    with pytest.raises(TranscriptError) as caught:
        synthesize(TranscriptFiles([tmp_path]), seed=0, options=FAST, on_plan=searched.append)
    assert searched == []
    (problem,) = caught.value.problems
    assert problem.location().endswith("a.jsonl:2")
