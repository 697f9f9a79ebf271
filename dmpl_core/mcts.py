"""The ``mcts`` fork scheme (§6.2): UCT over the machine's own simulation.

Each iteration simulates from the fork: at planning forks inside the tree it picks branches by
UCB1, past the tree it picks uniformly with the session RNG (a random rollout), and the path is
valued exactly as lookahead values it (the best utility at a simulated pass end within the
horizon, −∞ for an error). Dialogue planning is deterministic given the choices, so a node keeps
the best value seen through it (max backup) rather than the mean. The search is anytime: it stops
at ``iterations`` or at ``time_ms``, whichever comes first, and answers with what it found.
"""

from __future__ import annotations

import math
import time
from typing import Any

from ._rng import below
from .machine import NEG_INF, Machine, SimBudget
from .planning import Outcome, _enter, _outcome, _safe_utility, _state_key, spawn
from .program import Stmt

DEFAULT_ITERATIONS = 1000
DEFAULT_DEPTH = 3
DEFAULT_TIME_MS = 1000.0
DEFAULT_EXPLORATION = 1.0
ERROR_PENALTY = 1.0  # below the worst finite value seen: an erroring path ranks last


class _Node:
    """A planning decision: per branch, visits and the best value seen through it."""

    __slots__ = ("best", "passes", "solved", "total", "visits", "width")

    def __init__(self) -> None:
        self.visits: dict[int, int] = {}
        self.total: dict[int, float] = {}  # sum of normalised rollout values, for the mean
        self.best: dict[int, float] = {}
        self.passes: dict[int, float] = {}
        self.solved: set[int] = set()  # edges whose whole future is known: never sampled again
        self.width = 0


class _Policy:
    """Chooses branches at the planning forks met during one iteration.

    Nodes are keyed by the simulated situation (a transposition table), so the many ways of
    reaching one situation share their statistics and the tree stays small.
    """

    def __init__(self, search: _Search) -> None:
        self.search = search
        self.rolling_out = False
        self.path: list[tuple[_Node, int]] = []
        self.random_after = 0

    def choose(self, m: Machine, s: Stmt, cands: list[tuple[int, Stmt, bool]]) -> int:
        indexes = [c[0] for c in cands]
        if self.rolling_out:  # past the tree: uniformly at random with the session RNG
            self.random_after += 1
            return indexes[self.search.rand(len(indexes))]
        key = (s.sid, m.sim_horizon - m.sim_passes, _state_key(m)) if m.sim else "root"
        node = self.search.nodes.setdefault(key, _Node())
        node.width = len(indexes)
        untried = [i for i in indexes if i not in node.visits]
        if untried:
            choice = untried[0]
            self.rolling_out = True  # one new edge per iteration, then a rollout
        else:
            open_ = [i for i in indexes if i not in node.solved] or indexes
            choice = self.search.ucb(node, open_)
        self.path.append((node, choice))
        self.random_after = 0
        return choice

    def backpropagate(self, value: float, passes: float) -> None:
        """Max backup; an edge whose path had no random choice after it is exact (solved)."""
        exact = self.random_after == 0
        for node, choice in reversed(self.path):
            node.visits[choice] = node.visits.get(choice, 0) + 1
            node.total[choice] = node.total.get(choice, 0.0) + self.search.normalised(value)
            if choice not in node.best or value > node.best[choice]:
                node.best[choice] = value
                node.passes[choice] = passes
            elif value == node.best[choice]:
                node.passes[choice] = min(node.passes[choice], passes)
            if exact:
                node.solved.add(choice)
            exact = exact and len(node.solved) == node.width


class _Search:
    def __init__(self, m: Machine, s: Stmt) -> None:
        self.m = m
        self.s = s
        self.rng = m.rng
        self.exploration = float(s.mcts.get("exploration", DEFAULT_EXPLORATION))
        self.lo = math.inf
        self.hi = -math.inf
        self.nodes: dict[Any, _Node] = {}

    def rand(self, n: int) -> int:
        self.rng, v = below(self.rng, n)
        return v

    def normalised(self, v: float) -> float:
        if v == NEG_INF:
            return -ERROR_PENALTY
        if self.hi <= self.lo:
            return 0.5
        return (v - self.lo) / (self.hi - self.lo)

    def ucb(self, node: _Node, indexes: list[int]) -> int:
        total = sum(node.visits[i] for i in indexes)
        log_total = math.log(max(total, 1))
        # Solved edges are exact: their best value is the value. Others are judged by the mean
        # of their rollouts (noisy but unbiased). Values are rescaled among the siblings, so
        # that small differences between good branches still steer the search.
        exploit = {
            i: self.normalised(node.best[i]) if i in node.solved else node.total[i] / node.visits[i]
            for i in indexes
        }
        lo, hi = min(exploit.values()), max(exploit.values())
        span = hi - lo if hi > lo else 1.0

        def score(i: int) -> tuple[float, int]:
            explore = self.exploration * math.sqrt(log_total / node.visits[i])
            return ((exploit[i] - lo) / span + explore, -i)

        return max(indexes, key=score)

    def record(self, v: float) -> None:
        if v > NEG_INF:
            self.lo = min(self.lo, v)
            self.hi = max(self.hi, v)


def decide_mcts(
    m: Machine, s: Stmt, cands: list[tuple[int, Stmt, bool]]
) -> tuple[Outcome | None, list[Outcome], SimBudget, dict[str, Any]]:
    """Run UCT from the fork ``s``: the chosen outcome (or None), the root outcomes, the
    simulation budget and the search's own figures (iterations run, nodes, solved)."""
    iterations = int(s.mcts.get("iterations", DEFAULT_ITERATIONS))
    horizon = int(s.mcts.get("depth", DEFAULT_DEPTH))
    deadline = time.perf_counter() + float(s.mcts.get("time_ms", DEFAULT_TIME_MS)) / 1000
    search = _Search(m, s)
    budget = SimBudget(m.limits.max_sim_steps)
    u0 = _safe_utility(m)
    by_index = {c[0]: c for c in cands}
    root_outcomes: dict[int, Outcome] = {}
    done = 0
    solved = False
    for n in range(iterations):
        if budget.spent or (n and time.perf_counter() > deadline):
            break
        done = n + 1
        policy = _Policy(search)
        index = policy.choose(m, s, cands)
        i, b, handler = by_index[index]
        child = spawn(m, budget, horizon, len(m.frames), 0)
        child.sim_policy = policy
        _enter(child, s, i)
        child._drive()
        o = _outcome(child, i, b, handler, u0)
        search.record(o.utility)
        policy.backpropagate(o.utility, o.passes)
        root = policy.path[0][0]
        if len(root.solved) == root.width:
            solved = True
            break  # the whole tree is known: the answer is exact
        prev = root_outcomes.get(i)
        if prev is None or (o.utility, -o.passes) > (prev.utility, -prev.passes):
            root_outcomes[i] = o
    m.rng = search.rng
    stats = {"iterations": done, "nodes": len(search.nodes), "solved": solved}
    outcomes = [root_outcomes[i] for i in sorted(root_outcomes)]
    if not outcomes:
        return None, [], budget, stats
    best = min(outcomes, key=Outcome.rank)
    if s.idle and m.has_utility() and not best.value > 0:
        return None, outcomes, budget, stats
    return best, outcomes, budget, stats
