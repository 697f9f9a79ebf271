"""Planning forks (§6.2–§6.3) and re-planning on input (§5.4), over simulated copies of the machine."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ._decisions import MAX_DECISION_CHARS, Decision
from .errors import DmplRuntimeError
from .machine import (
    FORK_C,
    IDLE,
    NEG_INF,
    RUNNING,
    SUSPENDED,
    Interrupted,
    Machine,
    SimBudget,
    Situation,
)
from .program import GREEDY, MCTS, RANDOM, Stmt
from .values import BuiltinOp, Closure, truthy

HANDLED = -1  # a nested decision already settled the simulated path


@dataclass
class Outcome:
    """What simulating one branch found (for choosing, and for the plan trace)."""

    index: int
    pointer: str
    handler: bool
    utility: float  # best utility at a simulated pass end (−∞: none, or an error)
    passes: float  # simulated passes to reach it
    kind: str  # how the path ended: horizon, idle, pop, end, error, budget
    error: str | None = None
    acts: list[Any] = field(default_factory=list)
    value: float = NEG_INF  # utility − the current utility
    situation: Situation | None = None  # where the best value was found
    gains: list[dict[str, Any]] = field(default_factory=list)  # which rules made the difference

    def rank(self) -> tuple[float, float, bool, int]:
        """§6.3 order: highest value, fewest passes, input handler, document order."""
        return (-self.value, self.passes, not self.handler, self.index)

    def to_json(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "pointer": self.pointer,
            "handler": self.handler,
            "value": _num(self.value),
            "utility": _num(self.utility),
            "passes": None if math.isinf(self.passes) else int(self.passes),
            "outcome": self.kind,
            "error": self.error,
            "acts": self.acts[:10],
            "gains": self.gains,
        }


def _num(x: float) -> float | str:
    if math.isinf(x):
        return "-inf" if x < 0 else "inf"
    return x


def spawn(m: Machine, budget: SimBudget, horizon: int, depth: int, passes: int) -> Machine:
    """A simulation copy of ``m`` (§6.3): cheap, because values are never mutated in place."""
    c = Machine.__new__(Machine)
    c.__dict__.update(m.__dict__)
    c.restore(m.snapshot().copy())
    c.sim = True
    c.sim_budget = budget
    c.sim_horizon = horizon
    c.sim_passes = passes
    c.sim_best = NEG_INF
    c.sim_best_passes = math.inf
    c.sim_depth = depth
    c.sim_kind = ""
    c.sim_error = None
    c.sim_pop = None
    c.sim_pop_u = NEG_INF
    c.sim_best_at = None
    c.sim_pop_at = None
    c.sim_acts = []
    c.status = RUNNING
    return c


def _enter(c: Machine, s: Stmt, index: int) -> None:
    c.frames[-1].stack.append([FORK_C, s, index])
    c.pending = s.children[index]
    c.pending_skip = True


def _total(c: Machine) -> tuple[float, float, Situation | None]:
    """A finished path's value, passes and situation: its best pass end, or the valued pop;
    −∞ for an error."""
    if c.sim_kind == "error":
        return NEG_INF, math.inf, None
    best, passes, situation = c.sim_best, c.sim_best_passes, c.sim_best_at
    if c.sim_kind in ("pop", "end") and c.sim_pop_u > best:
        best, passes, situation = c.sim_pop_u, c.sim_passes + 1, c.sim_pop_at
    return best, passes, situation


def _outcome(c: Machine, index: int, b: Stmt, handler: bool, u0: float) -> Outcome:
    best, passes, situation = _total(c)
    o = Outcome(index, b.pointer, handler, best, passes, c.sim_kind, c.sim_error, list(c.sim_acts))
    o.value = best - u0 if best > NEG_INF else NEG_INF
    o.situation = situation
    return o


def _safe_utility(m: Machine) -> float:
    if not m.has_utility():
        return 0.0
    try:
        return m.utility()
    except DmplRuntimeError:
        return NEG_INF


def candidates(m: Machine, s: Stmt) -> list[tuple[int, Stmt, bool]]:
    """The eligible branches with their input-handler flags (``Machine.eligible``, inlined:
    planning evaluates every branch at every simulated fork)."""
    out = []
    once = m.once
    for i, b in enumerate(s.children):
        if b.once and b.ident in once:
            continue
        cond = b.if_
        if cond is None:
            out.append((i, b, False))
            continue
        m.cur = b
        m.handler_hit = False
        if truthy(cond(m)):
            out.append((i, b, m.handler_hit))
    m.handler_hit = False
    m.cur = s
    return out


def _evaluate(
    m: Machine,
    s: Stmt,
    cands: list[tuple[int, Stmt, bool]],
    budget: SimBudget,
    horizon: int,
    passes: int,
) -> tuple[list[Outcome], list[Machine]]:
    u0 = _safe_utility(m)
    has_utility = m.has_utility()
    # Without utility every finished path is worth 0 at its first pass end, so the first branch
    # in tie-break order that does not fail is the choice (§6.3): stop there.
    order = cands if has_utility else sorted(cands, key=lambda c: (not c[2], c[0]))
    outcomes: list[Outcome] = []
    children: list[Machine] = []
    for i, b, handler in order:
        child = spawn(m, budget, horizon, len(m.frames), passes)
        _enter(child, s, i)
        child._drive()
        o = _outcome(child, i, b, handler, u0)
        outcomes.append(o)
        children.append(child)
        if not has_utility and o.utility > NEG_INF:
            break
    return outcomes, children


def _choose(m: Machine, outcomes: list[Outcome], idle: bool = True) -> Outcome | None:
    best = min(outcomes, key=Outcome.rank)
    if idle and m.has_utility() and not best.value > 0:
        return None  # nothing worth doing (§6.3); idle false runs the best anyway (§10.1)
    return best


def decide(m: Machine, s: Stmt) -> int | None:
    """Choose a branch of a planning fork (a fresh choice, §6.3)."""
    keyed = None if m.sim else _decision_key(m, s)
    if keyed is not None:
        known = m.program.decisions.get(keyed[0])
        if known is not None and m.alloc + known.alloc_reached <= m.limits.max_alloc:
            return _decided_before(m, s, known)
        return _decide_and_remember(m, s, *keyed)
    return _decide(m, s)


def _decision_key(m: Machine, s: Stmt) -> tuple[Any, int] | None:
    """The memo's key for a real decision at ``s`` (``_decisions``) and what it holds written
    out, or ``None`` when the decision may depend on more than the state (random draws, an
    enclosing fork's model, MCTS) or its key would be too large to keep."""
    if not m.remember_decisions or m.program.uses_random or m.model_rules is not None:
        return None
    if s.scheme == MCTS or _holds_operator(m):
        return None
    key = (s, m.limits, m.snapshot().key(m.tables, measure=True))
    size = m.tables.size  # (read now: the lookahead's own keys start it over)
    return (key, size) if size <= MAX_DECISION_CHARS else None


def _holds_operator(m: Machine) -> bool:
    """Whether a variable holds an operator: its key would freeze the closure's whole scope
    at every decision, which nothing bounds (and no such decision is remembered)."""
    for variables in [m.vars, *(f.saved for f in m.frames if f.saved is not None)]:
        for v in variables.values():
            t = type(v)
            if t is Closure or t is BuiltinOp:
                return True
    return False


def _decided_before(m: Machine, s: Stmt, known: Decision) -> int | None:
    """The remembered decision, charged to the meters as choosing it was."""
    if known.alloc_charged:
        m.charge(known.alloc_charged)
    if known.work_charged:
        m.work(known.work_charged)
    m.cur = s
    m.trace.append(dict(known.trace))
    return known.chosen


def _decide_and_remember(m: Machine, s: Stmt, key: Any, key_size: int) -> int | None:
    alloc, worked, traced, warned = m.alloc, m.worked, len(m.trace), bool(m.warned)
    budget = SimBudget(m.limits.max_sim_steps)
    chosen = _decide(m, s, budget)
    reached = max(budget.peak_alloc, m.alloc) - alloc
    if (not budget.spent and not warned and len(m.trace) == traced + 1
            and alloc + reached <= m.limits.max_alloc):
        decision = Decision(chosen, dict(m.trace[-1]), reached, m.alloc - alloc, m.worked - worked)
        m.program.decisions.add(key, decision, key_size)
    return chosen


def _decide(m: Machine, s: Stmt, budget: SimBudget | None = None) -> int | None:
    cands = candidates(m, s)
    if not cands:
        return None
    if m.sim:
        if m.sim_policy is not None:
            return int(m.sim_policy.choose(m, s, cands))
        return _decide_in_simulation(m, s, cands)
    if budget is None:
        budget = SimBudget(m.limits.max_sim_steps)
    once_marked = s.once and s.ident in m.once
    outer_model = m.model_rules
    if s.model is not None:
        m.model_rules = s.model  # §10.1: this fork's lookahead values situations by its model
    try:
        if s.scheme == MCTS:
            from .mcts import decide_mcts

            chosen, outcomes, budget, stats = decide_mcts(m, s, cands)
            entry = _plan_trace(m, s, "choose", outcomes, chosen, budget, None)
            entry["mcts"] = stats
            m.trace.append(entry)
            return None if chosen is None else chosen.index
        outcomes, _ = _evaluate(m, s, cands, budget, s.depth, 0)
        chosen = _choose(m, outcomes, s.idle)
        m.trace.append(_plan_trace(m, s, "choose", outcomes, chosen, budget, None))
    except Interrupted:
        # Barge-in while planning: the fork has not run; it is where the session now stands.
        m.pending = s
        m.pending_skip = False
        if once_marked:
            m.once.discard(s.ident)
        raise
    finally:
        m.model_rules = outer_model
    return None if chosen is None else chosen.index


def _state_key(m: Machine) -> Any:
    return m.snapshot().key(m.tables)


def _decide_in_simulation(m: Machine, s: Stmt, cands: list[tuple[int, Stmt, bool]]) -> int | None:
    """A planning fork met inside a simulation: choose over the remaining horizon (§6.3).

    Identical situations at the same remaining horizon are merged (a transposition table): the
    chosen branch's finished simulation stands in for re-running it.
    """
    budget = m.sim_budget
    assert budget is not None
    key = (s.sid, m.sim_horizon - m.sim_passes, _state_key(m)) if m.transpositions else None
    entry = budget.memo.get(key) if key is not None else None
    if entry is None:
        outcomes, children = _evaluate(m, s, cands, budget, m.sim_horizon, m.sim_passes)
        chosen = _choose(m, outcomes, s.idle)
        child = None if chosen is None else children[outcomes.index(chosen)]
        entry = (child, m.sim_passes)
        if key is not None and not budget.spent:
            budget.memo[key] = entry
    child, start = entry
    if child is None:
        return None
    shift = m.sim_passes - start
    if child.sim_kind == "pop" and child.sim_depth > m.sim_depth:
        # The nested decision's frame popped, but this path goes on in the caller: carry on from
        # the simulated state just before that pop.
        _adopt(m, child, shift)
        assert child.sim_pop is not None
        m._do_pop(child.sim_pop[1])
        return HANDLED
    best, passes, situation = _total(child)
    if child.sim_kind == "error":
        m.sim_error = child.sim_error
        m.sim_best, m.sim_best_passes = NEG_INF, math.inf
        m._sim_finish("error")
        return HANDLED
    _merge_best(m, best, passes + shift, situation)
    m.sim_acts.extend(child.sim_acts)
    m._sim_finish("budget" if child.sim_kind == "budget" else "nested")
    return HANDLED


def _merge_best(m: Machine, best: float, passes: float, situation: Situation | None) -> None:
    if best > m.sim_best:
        m.sim_best, m.sim_best_passes, m.sim_best_at = best, passes, situation


def _adopt(m: Machine, child: Machine, shift: int) -> None:
    m.restore(child.snapshot().copy())
    m.sim_passes = child.sim_passes + shift
    m.sim_acts.extend(child.sim_acts)
    _merge_best(m, child.sim_best, child.sim_best_passes + shift, child.sim_best_at)


# -- re-planning on input (§5.4) ----------------------------------------------------------------


def switch(m: Machine, k: int, j: int, index: int) -> None:
    """Make the fork at ``frames[k].stack[j]`` run branch ``index``, abandoning what is below."""
    frames = m.frames
    if k + 1 < len(frames):
        saved = frames[k + 1].saved
        assert saved is not None
        m.vars = saved
        saved_once = frames[k + 1].saved_once
        if saved_once is not None:
            m.once = saved_once  # §10.5: the abandoned runs' once-sets go too
        del frames[k + 1 :]
    m.env = m.vars
    frame = frames[k]
    del frame.stack[j + 1 :]
    cursor = frame.stack[j]
    cursor[2] = index
    s: Stmt = cursor[1]
    m.pending = s.children[index]
    m.pending_skip = True
    m.input_consumed = True
    frame.in_pass = True
    frame.progress = True
    m.status = RUNNING


def replan(m: Machine, previous: str) -> bool:
    """Walk the recorded path from the outermost root; switch at the first fork that preempts."""
    start = len(m.trace)
    try:
        return _replan_path(m, previous)
    finally:
        if previous == RUNNING:
            _mark_barge_in(m.trace[start:])


def _mark_barge_in(entries: list[dict[str, Any]]) -> None:
    """Input while acts were still being delivered (§5.5): say so in each re-plan's reason."""
    for e in entries:
        if e.get("type") == "replan":
            e["barge_in"] = True
            e["reason"] = ("The user spoke while the bot was still talking (barge-in), so the "
                           "path under way was reconsidered. " + str(e.get("reason", "")))


def _replan_path(m: Machine, previous: str) -> bool:
    frames = m.frames
    for k in range(len(frames)):
        env_k = frames[k + 1].saved if k + 1 < len(frames) else m.vars
        assert env_k is not None
        for j, cursor in enumerate(frames[k].stack):
            if cursor[0] != FORK_C:
                continue
            s: Stmt = cursor[1]
            new = _reconsider(m, k, j, s, cursor[2], env_k, previous)
            if m.fork_chooser is not None:
                new = _ask_chooser_on_path(m, s, cursor[2], new, env_k)
            if new is not None:
                switch(m, k, j, new)
                return True
    return False


def _ask_chooser_on_path(
    m: Machine, s: Stmt, recorded: int, new: int | None, env: dict[str, Any]
) -> int | None:
    """A fork chooser also has its say at re-planning: keep the recorded branch, or switch."""
    assert m.fork_chooser is not None
    saved_env = m.env
    m.env = env
    try:
        options = sorted({recorded, *(i for i, b, _ in candidates(m, s))})
    finally:
        m.env = saved_env
    picked = m.fork_chooser(s.pointer, options, recorded if new is None else new)
    if picked is not None and picked not in options:
        raise DmplRuntimeError(
            "type_error", f"the fork chooser picked branch {picked!r}, not one of {options}"
        )
    return None if picked is None or picked == recorded else picked


def _reconsider(
    m: Machine, k: int, j: int, s: Stmt, recorded: int, env: dict[str, Any], previous: str
) -> int | None:
    saved_env = m.env
    m.env = env
    try:
        if s.scheme_expr is not None:  # §10.1: after a reload the cursor holds the original
            try:
                s = m.program.scheme_at_run_time(s, s.scheme_expr(m))
            except DmplRuntimeError:
                return None  # the scheme no longer evaluates: keep the committed branch
        if s.scheme == GREEDY:
            new = m._first_eligible(s, before=recorded)
            if new is not None:
                m.trace.append(_switch_trace(m, s, recorded, new, "first_eligible"))
            return new
        alts = [c for c in candidates(m, s) if c[0] != recorded]
    finally:
        m.env = saved_env
    handlers = [c for c in alts if c[2]]
    if s.scheme == RANDOM:
        if handlers:
            m.trace.append(_switch_trace(m, s, recorded, handlers[0][0], "handler"))
            return handlers[0][0]
        return None
    if not alts:
        return None
    outer_model = m.model_rules
    if s.model is not None:
        m.model_rules = s.model  # §10.1: the fork's model values its re-planning too
    try:
        return _reconsider_planning(m, k, j, s, recorded, alts, handlers, previous)
    finally:
        m.model_rules = outer_model


def _reconsider_planning(
    m: Machine, k: int, j: int, s: Stmt, recorded: int, alts: list[tuple[int, Stmt, bool]],
    handlers: list[tuple[int, Stmt, bool]], previous: str,
) -> int | None:
    budget = SimBudget(m.limits.max_sim_steps)
    if handlers:
        if len(handlers) == 1:
            m.trace.append(_switch_trace(m, s, recorded, handlers[0][0], "handler"))
            return handlers[0][0]
        outcomes = [_simulate_switch(m, k, j, s, c, budget) for c in handlers]
        best = min(outcomes, key=Outcome.rank)
        m.trace.append(_plan_trace(m, s, "replan", outcomes, best, budget, None))
        return best.index
    cont = _simulate_continue(m, k, s, recorded, budget, previous)
    outcomes = [_simulate_switch(m, k, j, s, c, budget) for c in alts]
    better = [o for o in outcomes if o.value > cont.value]
    chosen = min(better, key=Outcome.rank) if better else None
    m.trace.append(_plan_trace(m, s, "replan", outcomes, chosen, budget, cont))
    return None if chosen is None else chosen.index


def _simulate_switch(
    m: Machine, k: int, j: int, s: Stmt, cand: tuple[int, Stmt, bool], budget: SimBudget
) -> Outcome:
    i, b, handler = cand
    child = spawn(m, budget, s.depth, k + 1, 0)
    switch(child, k, j, i)
    child._drive()
    return _outcome(child, i, b, handler, _safe_utility(m))


def _simulate_continue(
    m: Machine, k: int, s: Stmt, recorded: int, budget: SimBudget, previous: str
) -> Outcome:
    child = spawn(m, budget, s.depth, k + 1, 0)
    if previous == IDLE:
        child._start_pass_with_input()
    elif previous == SUSPENDED:
        child.status = RUNNING
    child._drive()
    return _outcome(child, recorded, s.children[recorded], False, _safe_utility(m))


# -- the plan trace ---------------------------------------------------------------------------


def _switch_trace(m: Machine, s: Stmt, recorded: int, new: int, why: str) -> dict[str, Any]:
    """A re-plan that switched branches without weighing them; ``why`` is ``first_eligible``
    (a greedy fork's earlier branch applies now) or ``handler`` (the branch handles the input)."""
    from .explain import explain_switch

    entry: dict[str, Any] = {
        "type": "replan",
        "pointer": s.pointer,
        "recorded": recorded,
        "chosen": new,
        "switch": why,
    }
    entry["reason"] = explain_switch(entry, s, m.program)
    return entry


def _plan_trace(
    m: Machine,
    s: Stmt,
    mode: str,
    outcomes: list[Outcome],
    chosen: Outcome | None,
    budget: SimBudget,
    continuing: Outcome | None,
) -> dict[str, Any]:
    from .explain import explain

    now = _attribute_gains(m, outcomes if continuing is None else [*outcomes, continuing])
    entry: dict[str, Any] = {
        "type": "plan" if mode == "choose" else "replan",
        "pointer": s.pointer,
        "horizon": s.depth,
        "utility_now": _num(_safe_utility(m) if now is None else sum(now)),
        "branches": [o.to_json() for o in sorted(outcomes, key=lambda o: o.index)],
        "chosen": None if chosen is None else chosen.index,
        "sim_steps": m.limits.max_sim_steps - max(budget.remaining, 0),
        "budget_spent": budget.spent,
    }
    if continuing is not None:
        entry["recorded"] = continuing.index
        entry["continuing"] = continuing.to_json()
    if not s.idle:
        entry["idle"] = False  # §10.1: this fork runs its best branch even when none improves
    entry["reason"] = explain(entry, m.program)
    return entry


def _attribute_gains(m: Machine, outcomes: list[Outcome]) -> list[float] | None:
    """For explanations: which utility rules change between now and each branch's best
    situation, and by how much. What each rule adds now (``None``: no utility, or a rule
    fails now)."""
    if not m.has_utility():
        return None
    rules = m.utility_rules()
    try:
        now = m.contributions()
    except DmplRuntimeError:
        return None
    saved = m.vars
    try:
        for o in outcomes:
            at = o.situation
            if at is None:
                continue
            if at.rules is rules and at.parts is not None:
                later = at.parts  # valued by these rules when the simulation found it
            else:
                m.vars = at.vars
                try:
                    later = m.contributions()
                except DmplRuntimeError:
                    continue
            o.gains = [
                {"rule": r.label, "pointer": r.pointer, "delta": b - a}
                for r, a, b in zip(rules, now, later, strict=True)
                if b != a
            ]
    finally:
        m.vars = saved
    return now
