"""Plan-MCMC over the parameters Θ (the atomic conditions guarding each action pattern).

Each iteration proposes ``candidates`` programs that differ from the current one by a
single θ (a condition added, dropped or generalised, a rule dropped, two neighbouring
rules swapped), samples a parse graph from each on every training transcript's inputs,
and scores it by global alignment against the observed acts. The per-transcript costs
form a histogram of ``bins`` bins; the candidate's weight is the histogram mass beyond
``epsilon`` (the share of transcripts reproduced well enough) times
``exp(-energy / temperature)``, where energy = −total alignment score + a description
length penalty; acceptance is Metropolis on that weight. Seeded and deterministic.
"""

from __future__ import annotations

import math
import random
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from dmpl_core.synthesis._model import (
    ANY,
    NONE,
    START,
    SURE,
    UNREAD,
    Compiled,
    Rule,
    prefixes,
    run_groups,
)
from dmpl_core.synthesis.alignment import nw_score
from dmpl_core.synthesis.andor import ANY_INPUT, AndOrGraph

INPUT_MARK = "\x00input"
Progress = Callable[[int, float, float], None]  # (iteration, best cost, acceptance rate)


DEFAULT_ITERATIONS = 1500  # per chain, when nothing sized the search


@dataclass(frozen=True)
class Options:
    """Search settings (defaults measured in docs/synthesis.md)."""

    iterations: int | None = None  # per chain; None: sized to the transcripts by synthesize
    chains: int = 4
    candidates: int = 1
    bins: int = 20
    epsilon: float = 20 / 3
    temperature: float = 0.5
    literal_cost: float = 0.3
    rule_cost: float = 0.5
    progress_every: int = 50


@dataclass
class Result:
    rules: list[Rule]
    cost: float
    history: list[tuple[int, float, float]] = field(default_factory=list)
    accepted: int = 0
    iterations: int = 0


class _Problem:
    def __init__(self, graph: AndOrGraph, opts: Options) -> None:
        self.graph = graph
        self.opts = opts
        self.c = Compiled(graph)
        # Sufficient statistics: transcripts with the same inputs and observed acts get the
        # same score from every program, so each distinct pair is scored once and counted
        # with its multiplicity (exactly the sum over transcripts, at a fraction of the cost
        # on a large log, where most conversations take a few common paths).
        distinct: dict[tuple[tuple[str, ...], tuple[str, ...]], int] = {}
        for g in graph.graphs:
            key = (tuple(str(v) for k, v in g.steps if k == "input"),
                   tuple(_tokens(graph, g.steps)))
            distinct[key] = distinct.get(key, 0) + g.count
        self.inputs = [list(i) for i, _ in distinct]
        self.observed = [list(o) for _, o in distinct]
        self.counts = list(distinct.values())
        self.total = sum(self.counts)
        self.must_pool, self.mustnot_pool = self._pools()

    def _pools(self) -> tuple[dict[int, list[str]], dict[int, list[str]]]:
        """Per pattern: the keys true (false) in the state before every observed
        occurrence, so that adding them as a condition keeps those occurrences."""
        c = self.c
        seen: dict[int, list[int]] = {}
        for g in self.graph.graphs:
            for pid, state in c.situations(g.steps):
                seen.setdefault(pid, []).append(state)
        must: dict[int, list[str]] = {}
        mustnot: dict[int, list[str]] = {}
        for pid, states in seen.items():
            all_true = ~0
            any_true = 0
            for st in states:
                all_true &= st
                any_true |= st
            # an unread or a confident input is the context list's (``_backoff``), not the search's
            keys = [k for k in c.keys if k not in (UNREAD, SURE)]
            must[pid] = [k for k in keys if all_true & c.bit[k]]
            mustnot[pid] = [k for k in keys if not any_true & c.bit[k]]
        return must, mustnot

    def scores(self, rules: Sequence[Rule]) -> list[int]:
        """The alignment score of each *distinct* (inputs, observed) pair (``counts``)."""
        compiled = [(r.pattern, self.c.mask(r.must), self.c.mask(r.mustnot)) for r in rules]
        out = []
        for inputs, obs in zip(self.inputs, self.observed, strict=True):
            groups = run_groups(self.c, compiled, inputs)
            syn = _tokens(self.graph, [s for k, g in enumerate(groups) for s in _steps(k, g)])
            out.append(nw_score(syn, obs))
        return out

    def weigh(self, rules: Sequence[Rule]) -> tuple[float, float]:
        """(log weight, energy) of a program."""
        scores = self.scores(rules)
        o = self.opts
        total = sum(s * n for s, n in zip(scores, self.counts, strict=True))
        energy = -total + o.literal_cost * sum(r.size() for r in rules) + o.rule_cost * len(rules)
        mass = 0
        for s, obs, n in zip(scores, self.observed, self.counts, strict=True):
            quality = s / len(obs) if obs else 1.0  # in [-2, 1] unless the policy babbles
            cost_bin = min(o.bins - 1, max(0, int((1.0 - quality) / 3.0 * o.bins)))
            mass += n * (cost_bin < o.bins - o.epsilon)  # histogram mass beyond ε (good side)
        share = (mass + 0.5) / (self.total + 0.5)
        return math.log(share) - energy / o.temperature, energy


def _common_prefix(labels: Sequence[str]) -> str | None:
    parts = [x.split(".") for x in labels]
    common: list[str] = []
    for segs in zip(*parts, strict=False):
        if len(set(segs)) != 1:
            break
        common.append(segs[0])
    return ".".join(common) if common else None


def _input_key(labels: Sequence[str | None]) -> str:
    if all(x is None for x in labels):
        return NONE
    if any(x is None for x in labels) or ANY_INPUT in labels:
        return ANY
    distinct = sorted({str(x) for x in labels})
    if len(distinct) == 1:
        return f"in:{distinct[0]}"
    pre = _common_prefix(distinct)
    return f"inp:{pre}" if pre else ANY


def _steps(k: int, group: Sequence[int]) -> list[tuple[str, str | int]]:
    head: list[tuple[str, str | int]] = [("input", "")] if k else []
    return head + [("act", pid) for pid in group]


def _tokens(graph: AndOrGraph, steps: Sequence[tuple[str, str | int]]) -> list[str]:
    """Acts with a marker per input: aligning these also checks *when* an act comes."""
    out: list[str] = []
    for kind, value in steps:
        if kind == "input":
            out.append(INPUT_MARK)
        else:
            out.extend(graph.patterns[int(value)].acts)
    return out


def initial_rules(graph: AndOrGraph) -> list[Rule]:
    """The merged parse graphs as rules: for every observed (previous pattern → pattern)
    edge, one rule whose input condition is the least general one covering the inputs
    seen on that edge (same label, common prefix, or any input); ordered by where the
    pattern tends to occur, most frequent edge first."""
    # (an exact sum, so a log merged by path orders its rules as the transcripts would)
    position: dict[int, list[float]] = {}
    weight: Counter[int] = Counter()
    for g in graph.graphs:
        acts = [v for k, v in g.steps if k == "act"]
        for i, pid in enumerate(acts):
            position.setdefault(int(pid), []).append(g.count * i / max(1, len(acts) - 1))
            weight[int(pid)] += g.count
    mean = {p: math.fsum(v) / weight[p] for p, v in position.items()}
    merged: dict[tuple[int | None, int], list[str | None]] = {}
    counts: dict[tuple[int | None, int], int] = {}
    for (prev, label, pid), count in graph.edges.items():
        merged.setdefault((prev, pid), []).append(label)
        counts[(prev, pid)] = counts.get((prev, pid), 0) + count
    rules = []
    for (prev, pid), labels in merged.items():
        must = {START if prev is None else f"at:{prev}", _input_key(labels)}
        rules.append((mean[pid], -counts[(prev, pid)], Rule(pid, frozenset(must))))
    rules.sort(key=lambda x: (x[0], x[1], x[2].pattern))
    return [r for _, _, r in rules]


def _propose(rules: list[Rule], prob: _Problem, rng: random.Random) -> list[Rule] | None:
    i = rng.randrange(len(rules))
    r = rules[i]
    move = rng.random()
    new = list(rules)
    if move < 0.3 and r.size() > 1:  # drop one condition
        lits = sorted(r.must) + [f"!{k}" for k in sorted(r.mustnot)]
        drop = rng.choice(lits)
        new[i] = Rule(r.pattern, r.must - {drop}, r.mustnot - {drop[1:]})
    elif move < 0.6:  # add one condition that every observed occurrence satisfies
        positive = rng.random() < 0.5
        pool = (prob.must_pool if positive else prob.mustnot_pool).get(r.pattern, [])
        if not pool:
            return None
        key = rng.choice(pool)
        if key in r.must or key in r.mustnot:
            return None
        if positive:
            new[i] = Rule(r.pattern, r.must | {key}, r.mustnot)
        else:
            new[i] = Rule(r.pattern, r.must, r.mustnot | {key})
    elif move < 0.75:  # generalise an input condition: label -> prefix -> any input
        keys = sorted(k for k in r.must if k.startswith(("in:", "inp:")))
        if not keys:
            return None
        key = rng.choice(keys)
        shorter = prefixes(key.partition(":")[2])
        general = f"inp:{rng.choice(shorter)}" if shorter else ANY
        new[i] = Rule(r.pattern, (r.must - {key}) | {general}, r.mustnot)
    elif move < 0.85:  # drop the rule
        if len(rules) <= 1:
            return None
        del new[i]
    else:  # move the rule to another place in the greedy priority
        j = rng.randrange(len(rules))
        if j == i:
            return None
        new.insert(j, new.pop(i))
    return new


def search(
    graph: AndOrGraph,
    seed: int = 0,
    options: Options | None = None,
    progress: Progress | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> Result:
    """Run ``chains`` Plan-MCMC chains from the merged parse graphs (seeds derived from
    ``seed``); returns the best program any chain saw.

    The chains are independent: with more than one worker (``_parallel.executor``: the
    machine's cores, or a configured cluster) they run at the same time, in slices of
    ``progress_every`` iterations so that progress is reported and a stop is honoured
    between slices. The result is the same as one after the other: each chain's state,
    its random generator included, travels with its slices."""
    from dmpl_core.synthesis._parallel import executor

    opts = options or Options()
    iterations = opts.iterations if opts.iterations is not None else DEFAULT_ITERATIONS
    opts = replace(opts, iterations=iterations)
    chains = max(1, opts.chains)
    states = [_start(graph, opts, seed * 7919 + c) for c in range(chains)]
    prob = _Problem(graph, opts)
    pool = executor(chains, len(prob.counts) * iterations * chains) if chains > 1 else None
    if pool is None:
        done = 0
        for k, st in enumerate(states):
            floor = min((x.best_e for x in states[:k]), default=math.inf)

            def relay(it: int, cost: float, rate: float, base: int = done,
                      low: float = floor) -> None:
                if progress is not None:
                    progress(base + it, min(cost, low), rate)

            _advance(prob, st, iterations, opts, relay, should_stop)
            done += st.result.iterations
            if st.result.iterations < iterations:
                states = states[: k + 1]
                break  # stopped
    else:
        with pool as running:
            _run_parallel(running, graph, opts, states, progress, should_stop)
    return _merge(states, iterations)


@dataclass
class _Chain:
    """One chain's whole state between slices (picklable: it travels to workers)."""

    current: list[Rule]
    cur_w: float
    cur_e: float
    best: list[Rule]
    best_e: float
    rng: tuple[object, ...]
    result: Result


def _start(graph: AndOrGraph, opts: Options, seed: int) -> _Chain:
    rules = initial_rules(graph)
    return _Chain(rules, math.nan, math.nan, rules, math.nan,
                  random.Random(seed).getstate(), Result(rules, math.nan))


def _advance(prob: _Problem, st: _Chain, until: int, opts: Options, progress: Progress,
             should_stop: Callable[[], bool] | None) -> None:
    """Run ``st`` on to iteration ``until`` (or until stopped)."""
    rng = random.Random()
    rng.setstate(st.rng)
    result = st.result
    if math.isnan(st.cur_e):
        st.cur_w, st.cur_e = prob.weigh(st.current)
        st.best, st.best_e = st.current, st.cur_e
    current, cur_w, cur_e, best, best_e = st.current, st.cur_w, st.cur_e, st.best, st.best_e
    for it in range(result.iterations + 1, until + 1):
        if should_stop is not None and should_stop():
            break
        proposals = []
        for _ in range(opts.candidates):
            cand = _propose(current, prob, rng)
            if cand is not None:
                proposals.append((cand, *prob.weigh(cand)))
        if proposals:
            weights = [math.exp(min(0.0, w - cur_w)) for _, w, _ in proposals]
            pick = rng.choices(range(len(proposals)), weights=weights)[0] if len(proposals) > 1 else 0
            cand, w, e = proposals[pick]
            if rng.random() < weights[pick]:
                current, cur_w, cur_e = cand, w, e
                result.accepted += 1
                if e < best_e:
                    best, best_e = cand, e
        result.iterations = it
        assert opts.iterations is not None  # search() sized it
        if it % opts.progress_every == 0 or it == opts.iterations:
            point = (it, best_e, result.accepted / it)
            result.history.append(point)
            progress(*point)
    st.current, st.cur_w, st.cur_e, st.best, st.best_e = current, cur_w, cur_e, best, best_e
    st.rng = rng.getstate()
    result.rules, result.cost = best, best_e


def _slice(graph: AndOrGraph, opts: Options, st: _Chain, until: int) -> _Chain:
    """One slice of one chain, as a worker runs it (module level: it must pickle)."""
    _advance(_Problem(graph, opts), st, until, opts, lambda *_: None, None)
    return st


def _run_parallel(pool: Any, graph: AndOrGraph, opts: Options, states: list[_Chain],
                  progress: Progress | None, should_stop: Callable[[], bool] | None) -> None:
    assert opts.iterations is not None
    step = max(1, opts.progress_every)
    while True:
        if should_stop is not None and should_stop():
            return
        live = [k for k, st in enumerate(states) if st.result.iterations < opts.iterations]
        if not live:
            return
        futures = {k: pool.submit(_slice, graph, opts, states[k],
                                  min(opts.iterations, states[k].result.iterations + step))
                   for k in live}
        for k, fut in futures.items():
            states[k] = fut.result()
        if progress is not None:
            done = sum(st.result.iterations for st in states)
            best = min(st.best_e for st in states)
            accepted = sum(st.result.accepted for st in states)
            progress(done, best, accepted / max(1, done))


def _merge(states: list[_Chain], iterations: int) -> Result:
    """The best program over the chains (the first on a tie, as one after the other), with
    the chains' histories laid end to end."""
    best: Result | None = None
    done = 0
    for st in states:
        res = st.result
        if best is None or res.cost < best.cost:
            best = Result(res.rules, res.cost, best.history if best else [], 0, 0)
        best.history.extend((done + i, c, a) for i, c, a in res.history)
        done += res.iterations
        best.accepted += res.accepted
        best.iterations = done
    assert best is not None
    return best
