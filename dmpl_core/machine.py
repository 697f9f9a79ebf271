"""The resumable statement machine (§3–§5, §8, §9).

Control flow lives in an explicit stack of frames and cursors, never in the Python call stack, so
the machine can stop after any statement, be persisted as JSON and resume in another process.
Operator bodies and ``@use`` sandboxes are pure (no acts, awaits or runs), so they run by plain
recursion. Planning (§6) runs copies of the machine in simulation mode; see ``planning.py``.
"""

from __future__ import annotations

import itertools
import math
import sys
import time
from collections.abc import Callable
from typing import Any

from ._frozen import FrozenTables
from ._metered import deep_equal, written_size
from ._state import MachineState
from .errors import DmplRuntimeError
from .limits import Limits
from .nlu import normalize_text
from .operators import BUILTINS, READ_ONLY_SYMBOLS, check_arity
from .program import (
    ACT,
    DEF,
    DO,
    FORK,
    GREEDY,
    HOP,
    POP,
    RANDOM,
    RUN,
    SET,
    USE,
    Program,
    Stmt,
    UtilityRule,
)
from .values import BuiltinOp, Closure, describe, equal, truthy

# Operator bodies recurse in Python; max_depth (default 200) is the language's own limit.
sys.setrecursionlimit(max(sys.getrecursionlimit(), 20_000))

NEW, RUNNING, SUSPENDED, IDLE, ENDED, DONE = "new", "running", "suspended", "idle", "ended", "done"
DO_C, FORK_C, RUN_C, AWAIT_C = 0, 1, 2, 3
CURSOR_NAMES = ("do", "fork", "run", "await")
UNKNOWN_INPUT: dict[str, Any] = {"text": None, "intent": None, "entities": {}, "confidence": 0.0}
_MISSING = object()
_RESERVED = frozenset(BUILTINS) | READ_ONLY_SYMBOLS
NEG_INF = -math.inf
# The allocation and work meters look at the clock once per this many units (§2.8, §4.3).
METER_POLL = 1 << 16


class Situation:
    """Where a simulated path found a value (§6.3): the variables there, and what each
    utility rule of ``rules`` added there (``None`` without utility), kept so that the plan
    trace's explanation does not evaluate the rules again."""

    __slots__ = ("parts", "rules", "vars")

    def __init__(self, vars: dict[str, Any], rules: list[UtilityRule] | None,
                 parts: list[float] | None) -> None:
        self.vars = vars
        self.rules = rules
        self.parts = parts


class Frame:
    """A component activation: its root, the caller's saved variables, ``_args``, its path."""

    __slots__ = ("args", "component", "in_pass", "progress", "root", "saved", "saved_once", "stack")

    def __init__(
        self, component: str | None, root: Stmt, saved: dict[str, Any] | None, args: Any
    ) -> None:
        self.component = component
        self.root = root
        self.saved = saved
        self.saved_once: set[str] | None = None  # §10.5: the caller's once-set, back at @pop
        self.args = args
        self.stack: list[list[Any]] = []
        self.in_pass = False
        self.progress = False

    def copy(self) -> Frame:
        f = Frame(self.component, self.root, None if self.saved is None else dict(self.saved), self.args)
        f.stack = [c[:] for c in self.stack]
        f.saved_once = None if self.saved_once is None else set(self.saved_once)
        f.in_pass = self.in_pass
        f.progress = self.progress
        return f


class _Pop:
    __slots__ = ("value",)

    def __init__(self, value: Any) -> None:
        self.value = value


_HOP_OUT = object()  # a hop inside a @use sandbox: ends the sandbox's pass


class Interrupted(Exception):
    """``should_stop`` asked the turn to stop (barge-in, §5.5)."""


class BudgetSpent(Exception):
    """A per-input budget (§4.3) ran out: ``which`` names it."""

    def __init__(self, which: str) -> None:
        self.which = which


class SimBudgetSpent(Exception):
    """The shared simulation budget of one real decision ran out."""


class SimBudget:
    """``max_sim_steps`` shared by every path of one real decision, plus its transposition table."""

    __slots__ = ("memo", "peak_alloc", "remaining", "spent")

    def __init__(self, steps: int) -> None:
        self.remaining = steps
        self.spent = False
        self.memo: dict[Any, Any] = {}
        self.peak_alloc = 0  # the fullest allocation meter any of its paths ended with


class Machine:
    """The state and the stepping rules. ``Session`` adds the public entry points."""

    def __init__(self, program: Program, seed: int = 0, limits: Limits | None = None) -> None:
        from ._rng import seed_state

        self.program = program
        self.limits = limits or Limits()
        self.max_collection = self.limits.max_collection
        self.vars: dict[str, Any] = {}
        self.env: dict[str, Any] = self.vars
        self.frames: list[Frame] = []
        self.pending: Stmt | None = None
        self.pending_skip = False
        self.force_pass = False
        self.once: set[str] = set()
        self.inp: dict[str, Any] | None = None
        self.input_norm: str | None = None
        self.input_consumed = False
        self.ret_visible = False
        self.ret_value: Any = None
        self.rng = seed_state(seed)
        self.status = NEW
        self.result: Any = None
        self.act_seq = 0
        self.replan_needed = False
        # per turn (not persisted between turns)
        self.events: list[dict[str, Any]] = []
        self.trace: list[dict[str, Any]] = []
        self.cur: Stmt | None = None
        self.steps = 0
        self.turn_acts = 0
        self.reset_meters()
        self.hot: dict[Stmt, int] = {}
        self.deadline = math.inf
        self.should_stop: Callable[[], bool] | None = None
        self.depth = 0
        self.handler_hit = False
        self.warned: set[str] = set()
        # simulation (§6.3)
        self.sim = False
        self.sim_budget: SimBudget | None = None
        # Merge identical simulated situations (§6.3), and take a real planning decision made
        # before in the same situation (``_decisions``); off only to check it changes nothing.
        self.transpositions = True
        self.remember_decisions = True
        self.tables = FrozenTables(program)  # the situation keys' frozen tables (``_frozen``)
        self.sim_policy: Any = None  # MCTS: who chooses at planning forks inside a rollout
        # A caller's say over real fork choices (teacher forcing replays a transcript with it).
        self.fork_chooser: Callable[[str, list[int], int | None], int | None] | None = None
        self.sim_horizon = 0
        self.sim_passes = 0
        self.sim_best = NEG_INF
        self.sim_best_passes = math.inf
        self.sim_depth = 0
        self.sim_kind = ""
        self.sim_error: str | None = None
        self.sim_pop: tuple[Stmt, Any] | None = None
        self.sim_pop_u = NEG_INF
        self.sim_best_at: Situation | None = None  # the best pass end's situation
        self.sim_pop_at: Situation | None = None
        self.sim_acts: list[Any] = []
        # §10.1: a planning fork's own model values situations for its whole simulation.
        self.model_rules: list[UtilityRule] | None = None

    # -- the state as one object (``_state``) ------------------------------------------------------

    def snapshot(self) -> MachineState:
        """Where the machine stands, by reference (``.copy()`` it to keep it)."""
        return MachineState(self.vars, self.frames, self.pending, self.pending_skip,
                            self.force_pass, self.once, self.inp, self.input_norm,
                            self.input_consumed, self.ret_visible, self.ret_value, self.rng)

    def restore(self, st: MachineState) -> None:
        """Stand where ``st`` says (taken over by reference)."""
        self.vars = self.env = st.vars
        self.frames = st.frames
        self.pending = st.pending
        self.pending_skip = st.pending_skip
        self.force_pass = st.force_pass
        self.once = st.once
        self.inp = st.inp
        self.input_norm = st.input_norm
        self.input_consumed = st.input_consumed
        self.ret_visible = st.ret_visible
        self.ret_value = st.ret_value
        self.rng = st.rng

    # -- the meters (§2.8): what operators build and scan, paid for per result ------------------

    def reset_meters(self) -> None:
        self.alloc = 0
        self.alloc_poll = min(self.limits.max_alloc, METER_POLL)
        self.worked = 0
        self.work_poll = METER_POLL

    def charge(self, n: int) -> None:
        """``n`` more elements or characters built this turn, against ``max_alloc``."""
        a = self.alloc + n
        self.alloc = a
        if a > self.alloc_poll:
            self._alloc_poll(a)

    def _alloc_poll(self, a: int) -> None:
        limit = self.limits.max_alloc
        if a > limit:
            raise DmplRuntimeError(
                "limit_error",
                f"this turn built more than max_alloc = {limit:g} elements and characters",
            )
        self._poll_clock()
        self.alloc_poll = min(limit, a + METER_POLL)

    def work(self, n: int) -> None:
        """``n`` more elements scanned (compared, searched, folded): only the clock bounds it."""
        w = self.worked + n
        self.worked = w
        if w > self.work_poll:
            self._poll_clock()
            self.work_poll = w + METER_POLL

    def _poll_clock(self) -> None:
        if time.perf_counter() > self.deadline:
            raise BudgetSpent("max_ms")

    # -- the context operators see ----------------------------------------------------------------

    def apply(self, op: Any, args: list[Any]) -> Any:
        t = type(op)
        if t is BuiltinOp:
            check_arity(op, len(args))
            return op.fn(self, args)
        if t is Closure:
            return self.call_closure(op, args)
        if t is str:
            b = BUILTINS.get(op)
            if b is not None:
                return self.apply(b, args)
            v = self.env.get(op, _MISSING)
            if type(v) is Closure or type(v) is BuiltinOp:
                return self.apply(v, args)
            raise DmplRuntimeError("name_error", f"{op!r} does not name an operator")
        raise DmplRuntimeError("type_error", f"{describe(op)} is not an operator")

    def rand_below(self, n: int) -> int:
        from ._rng import below

        self.rng, v = below(self.rng, n)
        return v

    def input_matches(self, with_arg: bool, x: Any) -> bool:
        inp = self.inp
        if inp is None:
            return False
        if not with_arg:
            return True
        if inp is UNKNOWN_INPUT:
            return False
        intent = inp.get("intent")
        if type(x) is str and len(x) > 64:
            self.work(len(x))  # normalising reads the whole string
        if (intent is not None and equal(x, intent)) or (
            type(x) is str and self.input_norm is not None and normalize_text(x) == self.input_norm
        ):
            self.handler_hit = True
            return True
        return False

    def return_matches(self, with_arg: bool, x: Any) -> bool:
        if not self.ret_visible:
            return False
        return equal(self.ret_value, x) if with_arg else True

    def input_view(self) -> Any:
        """``_input`` (§2.7): the visible input's text, intent and entities, or null."""
        inp = self.inp
        if inp is None:
            return None
        return {"text": inp["text"], "intent": inp["intent"], "entities": inp["entities"]}

    def input_confidence(self) -> Any:
        """``_confidence``: how sure the reading of the visible input's intent is (1 for an
        intent that came with it, 0 for none), or null without a visible input."""
        inp = self.inp
        if inp is None:
            return None
        found = inp.get("confidence")
        if found is None:  # (a state written before the reading kept it)
            return 1.0 if inp.get("intent") is not None else 0.0
        return found

    def unbound(self, name: str) -> None:
        if not self.sim and name not in self.warned:
            self.warned.add(name)
            self.trace.append(
                {
                    "type": "warning",
                    "code": "unbound_symbol",
                    "name": name,
                    "pointer": self.cur.pointer if self.cur else "",
                    "message": f"{name!r} has no value yet; it reads as null",
                }
            )
        return None

    # -- the loop --------------------------------------------------------------------------------

    def _drive(self) -> None:
        """Run until the status leaves ``running``; turn errors and budgets into events."""
        while self.status == RUNNING:
            try:
                self._loop()
            except DmplRuntimeError as e:
                self._runtime_error(e)
            except SimBudgetSpent:
                self._sim_finish("budget")
            except BudgetSpent as b:
                self._exhausted(b.which)
            except RecursionError:
                self._runtime_error(DmplRuntimeError("limit_error", "the program nests too deeply"))
            except (MemoryError, OverflowError) as e:
                self._runtime_error(DmplRuntimeError("limit_error", f"out of range: {e}"))
            except (Interrupted, KeyboardInterrupt):
                raise
            except Exception as e:  # a bug of ours must not escape as a foreign exception
                self._runtime_error(DmplRuntimeError("internal_error", f"{type(e).__name__}: {e}"))

    def _loop(self) -> None:
        sim = self.sim
        max_steps = self.limits.max_steps
        while self.status == RUNNING:
            s = self.pending
            if s is not None:
                if sim:
                    self._sim_tick()
                else:
                    stop = self.should_stop
                    if stop is not None and stop():
                        raise Interrupted
                    if self.steps >= max_steps:
                        raise BudgetSpent("max_steps")
                    self.steps += 1
                    if not self.steps & 7:  # sample: the hottest statement of a runaway turn
                        hot = self.hot
                        hot[s] = hot.get(s, 0) + 1
                        if not self.steps & 1023 and time.perf_counter() > self.deadline:
                            raise BudgetSpent("max_ms")
                self.pending = None
                self._exec(s, self.pending_skip)
                continue
            frame = self.frames[-1]
            stack = frame.stack
            if not stack:
                self._end_pass(frame)
                continue
            cur = stack[-1]
            kind = cur[0]
            if kind == DO_C:
                i = cur[2]
                children = cur[1].children
                if i < len(children):
                    cur[2] = i + 1
                    self.pending = children[i]
                    self.pending_skip = False
                else:
                    stack.pop()
            elif kind == FORK_C:
                stack.pop()
            elif kind == AWAIT_C:
                self._resume_await(stack)
            else:  # a RUN cursor on top means its callee is gone: the @run is complete
                stack.pop()

    def _sim_tick(self) -> None:
        b = self.sim_budget
        assert b is not None
        b.remaining -= 1
        if b.remaining < 0:
            b.spent = True
            raise SimBudgetSpent
        if not b.remaining & 1023:  # the shared count: every path of the decision polls in turn
            stop = self.should_stop
            if stop is not None and stop():
                raise Interrupted
            if time.perf_counter() > self.deadline:
                raise BudgetSpent("max_ms")

    def _count_pure_step(self) -> None:
        if self.sim:
            self._sim_tick()
            return
        if self.steps >= self.limits.max_steps:
            raise BudgetSpent("max_steps")
        self.steps += 1
        if not self.steps & 1023 and time.perf_counter() > self.deadline:
            raise BudgetSpent("max_ms")

    # -- statements (§3.2) --------------------------------------------------------------------

    def _exec(self, s: Stmt, skip_if: bool) -> None:
        self.cur = s
        if not skip_if and s.if_ is not None and not truthy(s.if_(self)):
            return
        if s.once and s.ident in self.once:
            return
        if s.await_ is not None and not self._await(s):
            self.frames[-1].stack.append([AWAIT_C, s])
            self.status = SUSPENDED
            return
        self._fire(s)

    def _fire(self, s: Stmt) -> None:
        """§3.2 (4): mark ``once``, then run the effect."""
        if s.once:
            self.once.add(s.ident)
            self.frames[-1].progress = True
        _EFFECTS[s.kind](self, s)

    def _await(self, s: Stmt) -> bool:
        """§5.2: a consumed input is hidden first; a passing await consumes a visible input."""
        if self.inp is not None and self.input_consumed:
            self.inp = None
            self.input_norm = None
        if self.sim:  # §6.3: every await passes in simulation
            if self.inp is None:
                self.inp = UNKNOWN_INPUT
            self.input_consumed = True
            return True
        assert s.await_ is not None
        ok = truthy(s.await_(self))
        if ok and self.inp is not None:
            self.input_consumed = True
        return ok

    def _resume_await(self, stack: list[list[Any]]) -> None:
        cur = stack.pop()
        s: Stmt = cur[1]
        self.cur = s
        if not self._await(s):
            stack.append(cur)
            self.status = SUSPENDED
            return
        self._fire(s)

    def _act(self, s: Stmt) -> None:
        payload = s.expr(self)
        if written_size(payload, self.charge):  # the event is written out: pay for it in full
            raise DmplRuntimeError("type_error", "an act cannot carry an operator")
        self.frames[-1].progress = True
        if self.sim:
            if len(self.sim_acts) < 50:
                self.sim_acts.append(payload)
            return
        if self.turn_acts >= self.limits.max_acts:
            raise BudgetSpent("max_acts")
        self.turn_acts += 1
        self.act_seq += 1
        self.events.append({"type": "act", "seq": self.act_seq, "payload": payload, "pointer": s.pointer})

    def _check_name(self, name: Any) -> str:
        if type(name) is not str:
            raise DmplRuntimeError("type_error", f"a variable name must be a string, got {describe(name)}")
        if name in BUILTINS or name in READ_ONLY_SYMBOLS:
            raise DmplRuntimeError("name_error", f"{name!r} is built in and cannot be set")
        return name

    def _bind(self, name: Any, value: Any) -> None:
        if type(name) is not str or name in _RESERVED:
            name = self._check_name(name)
        env = self.vars
        old = env.get(name, _MISSING)
        if old is value:
            return
        if old is not _MISSING:
            t = type(value)
            same = deep_equal(old, value, self.work) if t is list or t is dict else equal(old, value)
            if same:
                return  # not a change (§4.2): keep the old value, closures included
        env[name] = value
        self.frames[-1].progress = True

    def _assign(self, s: Stmt, bind: Callable[[Any, Any], None]) -> None:
        names = s.expr(self)
        value = s.val(self)
        t = type(names)
        if t is str:
            bind(names, value)
        elif t is list:
            if type(value) is not list or len(value) != len(names):
                raise DmplRuntimeError(
                    "type_error", f"@set of {len(names)} names needs a list of {len(names)} values"
                )
            for n, v in zip(names, value, strict=True):
                bind(n, v)
        elif t is dict:
            if type(value) is not dict:
                raise DmplRuntimeError("type_error", "@set of a dictionary of names needs a dictionary value")
            for n, key in names.items():
                if type(key) is not str:
                    raise DmplRuntimeError("type_error", "@set: each key must be a string")
                bind(n, value.get(key))
        else:
            raise DmplRuntimeError(
                "type_error", f"@set needs a name, a list of names or a dictionary, got {describe(names)}"
            )

    def _set(self, s: Stmt) -> None:
        if s.set_name is not None:
            self._bind(s.set_name, s.val(self))
        else:
            self._assign(s, self._bind)

    def _make_closure(self, s: Stmt) -> tuple[str, Closure]:
        sig = s.expr(self)
        if type(sig) is not list or not sig or not all(type(x) is str for x in sig):
            raise DmplRuntimeError("type_error", "@def needs a list of names: [name, parameter, ...]")
        name = self._check_name(sig[0])
        assert s.body is not None
        env = dict(self.env)
        closure = Closure(s, name, tuple(sig[1:]), env)
        env[name] = closure
        return name, closure

    def _def(self, s: Stmt) -> None:
        name, closure = self._make_closure(s)
        self._bind(name, closure)

    def _run(self, s: Stmt) -> None:
        comp = s.expr(self)
        root = self.program.components.get(comp) if type(comp) is str else None
        if root is None:
            raise DmplRuntimeError("component_error", f"there is no component named {comp!r}")
        args = s.args(self) if s.args is not None else []
        if type(args) is not list:
            raise DmplRuntimeError("type_error", f"args of @run must be a list, got {describe(args)}")
        if len(self.frames) >= self.limits.max_depth:
            raise DmplRuntimeError("limit_error", f"more than {self.limits.max_depth} nested @runs")
        caller = self.frames[-1]
        caller.stack.append([RUN_C, s])
        caller.progress = True
        callee = Frame(comp, root, self.vars, args)
        # §10.5: a run starts with its own once-set for the component's statements.
        callee.saved_once = self.once
        self.once = self.once - self.program.component_onces.get(comp, frozenset())
        callee.in_pass = True
        callee.progress = self.inp is not None  # an input visible at the @run counts as received
        self.vars = dict(self.vars)
        self.env = self.vars
        self.ret_visible = False
        self.ret_value = None
        self.frames.append(callee)
        self.pending = root
        self.pending_skip = False

    def _pop(self, s: Stmt) -> None:
        value = s.expr(self)
        if self.sim and (len(self.frames) == 1 or len(self.frames) == self.sim_depth):
            self._sim_pop_out(s, value)
            return
        if len(self.frames) == 1:
            self.status = ENDED
            self.result = value
            self.events.append({"type": "end", "result": value})
            return
        self._do_pop(value)

    def _do_pop(self, value: Any) -> None:
        callee = self.frames.pop()
        assert callee.saved is not None
        self.vars = callee.saved
        self.env = self.vars
        if callee.saved_once is not None:
            self.once = callee.saved_once
        self.ret_visible = True
        self.ret_value = value
        caller = self.frames[-1]
        caller.stack.pop()  # the RUN cursor: the @run statement completes
        caller.progress = True

    def _hop(self, s: Stmt) -> None:
        frame = self.frames[-1]
        stack = frame.stack
        n = s.hop
        if n > len(stack):
            stack.clear()
            self.force_pass = True  # §3.3: past the root, the next pass starts at once
            return
        target: Stmt = stack[-n][1]
        del stack[-n:]
        self.pending = target
        self.pending_skip = False

    def _do(self, s: Stmt) -> None:
        if s.children:
            self.frames[-1].stack.append([DO_C, s, 0])

    def _fork(self, s: Stmt) -> None:
        if s.scheme_expr is not None:  # §10.1: a scheme evaluated when the fork is reached
            s = self.program.scheme_at_run_time(s, s.scheme_expr(self))
        if s.scheme == GREEDY:
            choice = self._first_eligible(s)
        elif s.scheme == RANDOM:
            choice = self._random_eligible(s)
        else:
            from .planning import decide

            choice = decide(self, s)
        if self.fork_chooser is not None and not self.sim and choice != -1:
            choice = self._ask_chooser(s, choice)
        if choice is None or choice < 0:
            return
        self.frames[-1].stack.append([FORK_C, s, choice])
        self.pending = s.children[choice]
        self.pending_skip = True

    def _ask_chooser(self, s: Stmt, choice: int | None) -> int | None:
        assert self.fork_chooser is not None
        options = [i for i, b in enumerate(s.children) if self.eligible(b)[0]]
        self.cur = s
        picked = self.fork_chooser(s.pointer, options, choice)
        if picked is not None and picked not in options:
            raise DmplRuntimeError(
                "type_error", f"the fork chooser picked branch {picked!r}, not one of {options}"
            )
        return picked

    def _use(self, s: Stmt) -> None:
        self._bind_imports(s, self._bind)

    # -- forks -----------------------------------------------------------------------------------

    def eligible(self, b: Stmt) -> tuple[bool, bool]:
        """(eligible, input handler): ``if`` holds and not a spent ``once`` (§3.3, §5.4)."""
        if b.once and b.ident in self.once:
            return False, False
        if b.if_ is None:
            return True, False
        self.cur = b
        self.handler_hit = False
        ok = truthy(b.if_(self))
        handler = ok and self.handler_hit
        self.handler_hit = False
        return ok, handler

    def _first_eligible(self, s: Stmt, before: int | None = None) -> int | None:
        for i, b in enumerate(s.children if before is None else s.children[:before]):
            if self.eligible(b)[0]:
                return i
        return None

    def _random_eligible(self, s: Stmt) -> int | None:
        options = [i for i, b in enumerate(s.children) if self.eligible(b)[0]]
        return options[self.rand_below(len(options))] if options else None

    # -- passes (§4) -----------------------------------------------------------------------------

    def _end_pass(self, frame: Frame) -> None:
        self._end_of_pass_hides()
        again = frame.progress or self.force_pass
        if self.sim:
            parts = self._sim_contributions()
            u = 0.0 if parts is None else sum(parts)
            self.sim_passes += 1
            if u > self.sim_best:
                self.sim_best = u
                self.sim_best_passes = self.sim_passes
                self.sim_best_at = self._situation(parts)
            if self.sim_passes >= self.sim_horizon or not again:
                self._sim_finish("horizon" if again else "idle")
                return
        self.force_pass = False
        if again:
            frame.progress = False
            frame.in_pass = True
            self.pending = frame.root
            self.pending_skip = False
        else:
            frame.in_pass = False
            self.status = IDLE

    def _end_of_pass_hides(self) -> None:
        """§5.2, §4.4: the end of a pass hides any input and any return value."""
        self.inp = None
        self.input_norm = None
        self.input_consumed = False
        self.ret_visible = False
        self.ret_value = None

    def _start_pass_with_input(self) -> None:
        frame = self.frames[-1]
        frame.in_pass = True
        frame.progress = True  # the pass received an input
        frame.stack.clear()
        self.pending = frame.root
        self.pending_skip = False
        self.status = RUNNING

    def _stop_pass(self) -> None:
        """Errors and budgets stop the pass and leave the session idle and usable (§8.2, §4.3)."""
        frame = self.frames[-1]
        frame.stack.clear()
        frame.in_pass = False
        frame.progress = False
        self.pending = None
        self.force_pass = False
        self._end_of_pass_hides()
        self.env = self.vars
        self.depth = 0
        self.status = IDLE

    def _runtime_error(self, e: DmplRuntimeError) -> None:
        pointer = e.pointer if e.pointer is not None else (self.cur.pointer if self.cur else "")
        if self.sim:
            self.sim_error = f"{e.code} at {pointer or '/'}: {e.message}"
            self._sim_finish("error")
            return
        event = {"type": "error", "code": e.code, "pointer": pointer, "message": e.message}
        if e.at and e.at != pointer:
            event["at"] = e.at  # the operator call inside the statement
        stmt = self.program.by_pointer.get(pointer)
        if stmt is not None and stmt.ident != pointer:
            event["id"] = stmt.ident  # §1.2: the statement's own identity, when it has one
        self.events.append(event)
        self._stop_pass()

    def _exhausted(self, which: str) -> None:
        if self.sim:
            # A wall-clock deadline inside a simulation ends the whole real turn.
            raise BudgetSpent(which)
        hottest = max(self.hot.items(), key=lambda kv: kv[1])[0] if self.hot else self.cur
        pointer = hottest.pointer if hottest is not None else ""
        limit = getattr(self.limits, which)
        self.events.append(
            {
                "type": "diagnostic",
                "code": "budget_exhausted",
                "budget": which,
                "pointer": pointer,
                "message": f"stopped after reaching {which} = {limit:g}; the statement run most "
                f"often was {pointer or '/'}",
            }
        )
        self._stop_pass()

    # -- pure execution: operator bodies and @use sandboxes ---------------------------------

    def call_closure(self, c: Closure, args: list[Any]) -> Any:
        if len(args) != len(c.params):
            raise DmplRuntimeError(
                "type_error", f"{c.name} takes {len(c.params)} argument(s), got {len(args)}"
            )
        if self.depth >= self.limits.max_depth:
            raise DmplRuntimeError("limit_error", f"more than {self.limits.max_depth} nested calls")
        env = dict(c.env)
        for p, a in zip(c.params, args, strict=True):
            env[p] = a
        saved = self.env
        self.env = env
        self.depth += 1
        body = c.stmt.body
        assert body is not None
        try:
            r = self._pure(body, False, False)
        finally:
            self.env = saved
            self.depth -= 1
        return r.value if type(r) is _Pop else None

    def _pure(self, s: Stmt, sandbox: bool, skip_if: bool) -> Any:
        """Run ``s`` purely; returns None, a ``_Pop`` or ``_HOP_OUT``."""
        self._count_pure_step()
        self.cur = s
        if not skip_if and s.if_ is not None and not truthy(s.if_(self)):
            return None
        if s.once and s.ident in self.once:
            return None
        where = "a @use sandbox" if sandbox else "an operator body"
        if s.await_ is not None:
            raise DmplRuntimeError("purity_error", f"await is not allowed in {where}")
        if s.once:
            self.once.add(s.ident)
        k = s.kind
        if k == DO:
            for c in s.children:
                r = self._pure(c, sandbox, False)
                if r is not None:
                    return r
            return None
        if k == FORK:  # §3.3, §6.3: greedy in sandboxes; only operator bodies keep random forks
            random = s.scheme == RANDOM and not sandbox
            choice = self._random_eligible(s) if random else self._first_eligible(s)
            return None if choice is None else self._pure(s.children[choice], sandbox, True)
        if k == SET:
            self._assign(s, self._bind_local)
            return None
        if k == DEF:
            name, closure = self._make_closure(s)
            self.env[name] = closure
            return None
        if k == POP:
            return _Pop(s.expr(self))
        if k == HOP:
            if sandbox:
                return _HOP_OUT
            raise DmplRuntimeError("type_error", "@hop is not allowed in an operator body")
        if k == USE:
            self._bind_imports(s, self._bind_local)
            return None
        name = "@act" if k == ACT else "@run"
        raise DmplRuntimeError("purity_error", f"{name} is not allowed in {where}")

    def _bind_local(self, name: Any, value: Any) -> None:
        self.env[self._check_name(name)] = value

    def _bind_imports(self, s: Stmt, bind: Callable[[Any, Any], None]) -> None:
        comp = s.expr(self)
        root = self.program.components.get(comp) if type(comp) is str else None
        if root is None:
            raise DmplRuntimeError("component_error", f"there is no component named {comp!r}")
        names: Any = s.imports(self) if s.imports is not None else None
        if type(names) is str:
            names = [names]
        if names is not None and (type(names) is not list or not all(type(n) is str for n in names)):
            raise DmplRuntimeError("type_error", "import must be a name or a list of names")
        if names is not None and "_" in names:
            names = None  # §10.4: import _ imports every symbol
        saved = self.env
        sandbox: dict[str, Any] = {}
        self.env = sandbox
        try:
            self._pure(root, True, False)
        finally:
            self.env = saved
        self.cur = s
        for n in sandbox if names is None else names:
            if n not in sandbox:
                raise DmplRuntimeError("name_error", f"component {comp!r} does not define {n!r}")
            bind(n, sandbox[n])

    # -- utility (§6.1) -------------------------------------------------------------------------

    def utility(self) -> float:
        """The utility of the current situation; raises DmplRuntimeError from a failing rule."""
        return sum(self.contributions())

    def contributions(self) -> list[float]:
        """What each utility rule adds in the current situation (§6.1), in document order."""
        saved = self.env
        self.env = self.vars
        try:
            return [self._rule_value(rule) for rule in self.utility_rules()]
        finally:
            self.env = saved

    def _rule_value(self, rule: UtilityRule) -> float:
        try:
            if rule.fluent is not None:
                return _potential(rule.points, self.vars.get(rule.fluent), rule.pointer)
            if rule.cond is not None and not truthy(rule.cond(self)):
                return 0.0
            r = rule.reward(self) if rule.reward is not None else 0
        except DmplRuntimeError as e:
            if e.pointer is None:
                e.pointer = rule.pointer
            raise
        if type(r) is bool or type(r) not in (int, float):
            raise DmplRuntimeError("type_error", f"a reward must be a number, got {describe(r)}", rule.pointer)
        return float(r)

    def utility_rules(self) -> list[UtilityRule]:
        """The rules that value situations now: a planning fork's model (§10.1) or the
        document's (§6.1)."""
        return self.model_rules if self.model_rules is not None else self.program.utility

    def has_utility(self) -> bool:
        return self.model_rules is not None or self.program.has_utility

    def _sim_contributions(self) -> list[float] | None:
        return self.contributions() if self.has_utility() else None

    def _situation(self, parts: list[float] | None) -> Situation:
        return Situation(dict(self.vars), None if parts is None else self.utility_rules(), parts)

    def _sim_finish(self, kind: str) -> None:
        self.sim_kind = kind
        self.status = DONE
        budget = self.sim_budget
        if budget is not None and self.alloc > budget.peak_alloc:
            budget.peak_alloc = self.alloc

    def _sim_pop_out(self, s: Stmt, value: Any) -> None:
        """§6.3: a pop out of the deciding frame (or a session end) is valued just before it."""
        parts = self._sim_contributions()
        self.sim_pop_u = 0.0 if parts is None else sum(parts)
        self.sim_pop_at = self._situation(parts)
        self.sim_pop = (s, value)
        self._sim_finish("pop" if len(self.frames) > 1 else "end")


def _potential(points: list[tuple[float, float]], v: Any, pointer: str) -> float:
    if v is None or not points:
        return 0.0
    if type(v) is bool:
        x = 1.0 if v else 0.0
    elif type(v) in (int, float):
        x = float(v)
    else:
        raise DmplRuntimeError("type_error", f"a fluent potential needs a number, got {describe(v)}", pointer)
    if x <= points[0][0]:
        return points[0][1]
    for (x0, u0), (x1, u1) in itertools.pairwise(points):
        if x <= x1:
            return u0 + (u1 - u0) * (x - x0) / (x1 - x0) if x1 != x0 else u1
    return points[-1][1]


_EFFECTS: list[Callable[[Machine, Stmt], None]] = [
    Machine._act,
    Machine._set,
    Machine._def,
    Machine._run,
    Machine._use,
    Machine._pop,
    Machine._hop,
    Machine._do,
    Machine._fork,
]
assert list(range(9)) == [ACT, SET, DEF, RUN, USE, POP, HOP, DO, FORK]
