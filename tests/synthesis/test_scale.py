"""Synthesis on a (small) log: the search's sufficient statistics are exact, notes stay
short, and a streamed set of files learns what the same transcripts in memory learn."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from dmpl_core import load_program
from dmpl_core.cli._load import read_document
from dmpl_core.synthesis import Options, load_files, load_transcripts, synthesize
from dmpl_core.synthesis._model import Compiled
from dmpl_core.synthesis.alignment import nw_score
from dmpl_core.synthesis.andor import build_graph
from dmpl_core.synthesis.emit import rules_of
from dmpl_core.synthesis.mcmc import _Problem, _tokens, initial_rules
from dmpl_core.synthesis.simulate import simulate

FAST = Options(iterations=40, chains=2)


@pytest.fixture(scope="module")
def log() -> list:
    return list(simulate(load_program(read_document("cake_vendor")), 40, seed=11))


def test_distinct_paths_weigh_exactly_as_every_transcript(log: list) -> None:
    doubled = log + [t.__class__(f"{t.id}-again", t.turns, t.meta, t.source) for t in log]
    graph = build_graph(doubled)
    prob = _Problem(graph, Options())
    assert sum(prob.counts) == len(doubled) and len(prob.counts) <= len(log)
    rules = initial_rules(graph)
    # the weighted energy is the plain sum over all transcripts
    c = Compiled(graph)
    from dmpl_core.synthesis._model import run_groups
    from dmpl_core.synthesis.mcmc import _steps
    compiled = [(r.pattern, c.mask(r.must), c.mask(r.mustnot)) for r in rules]
    plain = 0
    for g in graph.graphs:
        inputs = [str(v) for k, v in g.steps if k == "input"]
        groups = run_groups(c, compiled, inputs)
        syn = _tokens(graph, [s for k, grp in enumerate(groups) for s in _steps(k, grp)])
        plain += nw_score(syn, _tokens(graph, g.steps))
    _, energy = prob.weigh(rules)
    o = prob.opts
    penalty = o.literal_cost * sum(r.size() for r in rules) + o.rule_cost * len(rules)
    assert energy == pytest.approx(-plain + penalty)


def test_notes_name_a_few_transcripts_and_count_the_rest(log: list) -> None:
    result = synthesize(log, seed=0, options=FAST)
    assert result.report["transcripts"] == len(log)
    assert 0 < result.report["distinct_paths"] <= len(log)
    notes = [b["note"] for b in rules_of(result.document)]
    counted = [re.search(r"\(([^)]*) and (\d+) more\)$", n) for n in notes]
    assert any(counted)
    for m in filter(None, counted):
        assert len(m[1].split(", ")) == 8 and int(m[2]) > 0


def test_streamed_files_learn_what_the_list_learns(log: list, tmp_path: Path) -> None:
    for t in log:
        (tmp_path / f"{t.id}.json").write_text(json.dumps(t.to_json()), encoding="utf-8")
    streamed = load_transcripts([tmp_path])
    assert [t.to_json() for t in streamed] == [t.to_json() for t in log]
    # a generator of (name, bytes) is read one file at a time
    lazy = load_files((p.name, p.read_bytes()) for p in sorted(tmp_path.glob("*.json")))
    assert len(lazy) == len(log)
    a = synthesize(streamed, seed=3, options=FAST).document
    b = synthesize(log, seed=3, options=FAST).document
    assert a == b


def test_chains_on_two_processes_give_the_same_policy(log: list, monkeypatch: pytest.MonkeyPatch
                                                      ) -> None:
    from dmpl_core.synthesis import _parallel

    opts = Options(iterations=60, chains=3, progress_every=20)
    monkeypatch.setenv(_parallel.WORKERS_ENV, "1")
    here = synthesize(log, seed=5, options=opts)
    monkeypatch.setenv(_parallel.WORKERS_ENV, "2")
    monkeypatch.setattr(_parallel, "PARALLEL_WORK", 0)
    seen: list[int] = []
    there = synthesize(log, seed=5, options=opts, progress=lambda it, c, r: seen.append(it))
    assert there.document == here.document
    assert there.report["cost"] == here.report["cost"]
    assert there.report["iterations"] == here.report["iterations"] == 180
    assert seen == [60, 120, 180]  # a report per slice of every chain
    # a stop is honoured between slices
    calls = iter(range(1000))
    stopped = synthesize(log, seed=5, options=opts, should_stop=lambda: next(calls) >= 1)
    assert stopped.report["iterations"] < 180


def test_chains_on_a_two_worker_dask_cluster(log: list, monkeypatch: pytest.MonkeyPatch) -> None:
    distributed = pytest.importorskip("distributed")  # the 'cluster' extra, part of dev
    from dmpl_core.synthesis import _parallel

    opts = Options(iterations=40, chains=2, progress_every=20)
    monkeypatch.setenv(_parallel.WORKERS_ENV, "1")
    here = synthesize(log, seed=2, options=opts)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        monkeypatch.setenv(_parallel.CLUSTER_ENV, cluster.scheduler_address)
        seen: list[int] = []
        there = synthesize(log, seed=2, options=opts, progress=lambda it, c, r: seen.append(it))
        with distributed.Client(cluster) as client:
            # the scheduler ran the chains' slices (at least one task per chain and slice)
            prefixes = client.run_on_scheduler(
                lambda dask_scheduler: {k: sum(p.state_counts.values())
                                        for k, p in dask_scheduler.task_prefixes.items()})
            ran = client.run(lambda: True)
    assert len(ran) == 2
    assert prefixes.get("slice", 0) >= 4, prefixes
    assert there.document == here.document and seen == [40, 80]


def test_a_configured_cluster_without_dask_is_a_clear_error(monkeypatch: pytest.MonkeyPatch
                                                            ) -> None:
    import builtins

    from dmpl_core.errors import DmplError
    from dmpl_core.synthesis import _parallel

    real = builtins.__import__

    def no_dask(name: str, *a: object, **k: object) -> object:
        if name == "distributed":
            raise ImportError("no module named distributed")
        return real(name, *a, **k)  # type: ignore[arg-type]

    monkeypatch.setenv(_parallel.CLUSTER_ENV, "tcp://127.0.0.1:1")
    monkeypatch.setattr(builtins, "__import__", no_dask)
    with pytest.raises(DmplError, match="cluster' extra"), _parallel.executor(2):
        pass


def test_cross_reading_folds_on_two_processes_read_the_same(log: list,
                                                           monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    from dmpl_core.synthesis import _parallel
    from dmpl_core.synthesis._reading import FOLDS, readings, unlabelled_rows

    per = unlabelled_rows(log)
    assert len(per) > FOLDS  # folds, not leave one out
    monkeypatch.setenv(_parallel.WORKERS_ENV, "1")
    here = readings(per)
    monkeypatch.setenv(_parallel.WORKERS_ENV, "2")
    monkeypatch.setattr(_parallel, "PARALLEL_WORK", 0)
    assert readings(per) == here
    assert sum(len(r) for r in here) == sum(len(r) for r in per) > 0
