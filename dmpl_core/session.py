"""The public face of the machine: start, input, barge-in, persistence (§5, §9)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from ._metered import Allowance, Overflow, written_size
from ._state import MachineState
from .errors import DmplError, DmplRuntimeError
from .limits import Limits
from .machine import (
    AWAIT_C,
    ENDED,
    IDLE,
    NEW,
    RUNNING,
    SUSPENDED,
    BudgetSpent,
    Frame,
    Interrupted,
    Machine,
    SimBudgetSpent,
)
from .nlu import Reading, normalize_text, read_with
from .operators import BUILTINS
from .program import Program
from .values import BuiltinOp, Closure, decode, encode, public_json

STATE_FORMAT = "dmpl-session/1"


class SessionEnded(DmplError):
    """The session has ended (``@pop`` in main); it takes no more input."""


@dataclass
class Turn:
    """What one start, input or resume produced."""

    events: list[dict[str, Any]]
    status: str
    trace: list[dict[str, Any]] = field(default_factory=list)

    @property
    def acts(self) -> list[Any]:
        return [e["payload"] for e in self.events if e["type"] == "act"]

    @property
    def interrupted(self) -> bool:
        return self.status == RUNNING


class Session(Machine):
    """One conversation with a program. Not thread-safe: drive it from one thread at a time."""

    def __init__(
        self,
        program: Program,
        seed: int = 0,
        limits: Limits | None = None,
        nlu: Any = None,
        fork_chooser: Callable[[str, list[int], int | None], int | None] | None = None,
    ) -> None:
        """``fork_chooser(pointer, eligible, chosen) -> index | None``, when given, is asked at
        every real fork decision and may override the scheme's choice (e.g. teacher forcing)."""
        super().__init__(program, seed, limits)
        self.seed = seed
        self._nlu = nlu
        self.fork_chooser = fork_chooser
        self.replan_from = IDLE
        self._sizes: dict[int, tuple[Any, int]] = {}  # id → (value, its written size)
        self._encodings: dict[int, tuple[Any, Any]] = {}  # id → (value, its encoding)

    # -- entry points ----------------------------------------------------------------------

    def start(self, should_stop: Callable[[], bool] | None = None) -> Turn:
        """Bind the fluents and run until the session suspends, idles or ends."""
        if self.status != NEW:
            raise DmplError("this session has already started")
        self._begin_turn(should_stop)
        self.vars.update(self.program.fluents)
        main = Frame(None, self.program.main, None, None)
        main.in_pass = True
        self.frames = [main]
        self.pending = self.program.main
        self.status = RUNNING
        return self._run_turn()

    def input(
        self,
        text: str | None = None,
        intent: str | None = None,
        entities: dict[str, Any] | None = None,
        *,
        should_stop: Callable[[], bool] | None = None,
        cancelled: Iterable[int] = (),
    ) -> Turn:
        """Deliver one input (§5.1) and run until the session suspends, idles or ends.

        On a session whose last turn was stopped early (status ``running``) this is a barge-in
        (§5.5): ``cancelled`` names the acts the client never delivered, and the re-plan uses the
        current position as the path.
        """
        if self.status == NEW:
            raise DmplError("start the session before sending input")
        if self.status == ENDED:
            raise SessionEnded("this session has ended")
        if text is not None and not isinstance(text, str):
            raise DmplError("an input's text must be a string")
        if intent is not None and not isinstance(intent, str):
            raise DmplError("an input's intent must be a string")
        if text is None and intent is None:
            raise DmplError("an input needs a text or an intent")
        self._begin_turn(should_stop)
        seqs = sorted({int(s) for s in cancelled})
        if seqs:
            self.events.append({"type": "cancelled", "seqs": seqs})
        confidence = 1.0  # an intent that came with the input is certain
        if intent is None and text is not None:
            reading = self.understand(text)
            intent = reading.intent
            confidence = reading.confidence if intent is not None else 0.0
            # The trace says what was understood (intent, confidence, runner-up).
            self.trace.append({"type": "nlu", "text": text, **reading.to_json()})
        self.inp = {"text": text, "intent": intent, "entities": dict(entities or {}),
                    "confidence": confidence}
        self.input_norm = normalize_text(text) if text is not None else None
        self.input_consumed = False
        self.replan_from = self.status
        self.replan_needed = True
        self.status = RUNNING
        return self._run_turn()

    def resume(self, should_stop: Callable[[], bool] | None = None) -> Turn:
        """Continue a turn that ``should_stop`` interrupted."""
        if self.status != RUNNING:
            raise DmplError(f"nothing to resume: the session is {self.status}")
        self._begin_turn(should_stop, keep_counters=True)
        return self._run_turn()

    def classify(self, text: str) -> str | None:
        return self.understand(text).intent

    def understand(self, text: str) -> Reading:
        """The NLU's reading of ``text``: the intent, its confidence and the runner-up."""
        return read_with(self._nlu if self._nlu is not None else self.program.classifier, text)

    # -- the turn ---------------------------------------------------------------------------

    def _begin_turn(self, should_stop: Callable[[], bool] | None, keep_counters: bool = False) -> None:
        self.events = []
        self.trace = []
        self.warned = set()
        self.should_stop = should_stop
        if not keep_counters:
            self.steps = 0
            self.turn_acts = 0
            self.reset_meters()
            self.hot = {}
            self.turn_started = time.perf_counter()
        started = getattr(self, "turn_started", time.perf_counter())
        self.deadline = started + self.limits.max_ms / 1000 if math.isfinite(self.limits.max_ms) else math.inf

    def _run_turn(self) -> Turn:
        try:
            if self.replan_needed:
                self._replan_step()
            self._drive()
        except Interrupted:
            self.status = RUNNING
        finally:
            self.should_stop = None
        return Turn(self.events, self.status, self.trace)

    def _replan_step(self) -> None:
        from .planning import replan

        try:
            switched = replan(self, self.replan_from)
        except DmplRuntimeError as e:
            self.replan_needed = False
            self._runtime_error(e)
            return
        except BudgetSpent as b:
            self.replan_needed = False
            self._exhausted(b.which)
            return
        except SimBudgetSpent:  # pragma: no cover - real decisions catch it in their paths
            switched = False
        self.replan_needed = False
        if switched:
            return
        if self.replan_from == IDLE:
            self._start_pass_with_input()
        # suspended: the loop resumes at the awaiting statement; running: at the current position

    # -- views ------------------------------------------------------------------------------

    @property
    def variables(self) -> dict[str, Any]:
        """The current frame's variables, as JSON."""
        return public_json(self.vars)

    @property
    def path(self) -> list[str]:
        """Pointers of the statements on the current path, outermost first (§5.3)."""
        out: list[str] = []
        for f in self.frames:
            for c in f.stack:
                out.append(c[1].pointer)
        if self.pending is not None:
            out.append(self.pending.pointer)
        return out

    @property
    def waiting_at(self) -> str | None:
        if self.status == SUSPENDED and self.frames and self.frames[-1].stack:
            top = self.frames[-1].stack[-1]
            if top[0] == AWAIT_C:
                return top[1].pointer
        return None

    # -- persistence (§9.2) -----------------------------------------------------------------

    def state_problem(self, limit: int) -> str | None:
        """Why the state could not be written out in ``limit`` characters, or ``None``: a walk
        that stops as soon as it passes (a value shared many times over is written in full each
        time, so this is checked before ``to_state`` expands it), or at a value nested more
        than 100 levels deep (§2.8)."""
        count = Allowance(limit)
        rest = [self.inp, self.ret_value, self.result, sorted(self.once)]
        rest += [[f.saved, f.args] for f in self.frames]
        try:
            # As one walk of [vars, *rest] would count it (the list, then each item).
            count(len(rest) + 2)
            if not self._count_vars(count, limit):
                written_size(self.vars, count, closures=True, depth=1)
            for value in rest:
                written_size(value, count, closures=True, depth=1)
        except Overflow:
            return f"it would pass {limit} characters of JSON"
        except DmplRuntimeError as e:
            return f"it holds {e.message}"
        return None

    def _count_vars(self, count: Callable[[int], None], limit: int) -> bool:
        """Count the variables' written size from what earlier checks measured: values are
        never changed in place (§2), so a table a policy keeps is measured once, not with
        every persisted turn (it was most of a turn's state check). ``False`` (nothing
        counted) when a value holds an operator: a closure is counted once however many
        variables share it, which only the whole walk knows."""
        known = self._sizes
        initial = self.program.fluents
        sizes: dict[int, tuple[Any, int]] = {}
        total = len(self.vars) + 1
        for name, value in self.vars.items():
            total += len(name)
            t = type(value)
            if t is not list and t is not dict:
                if t is Closure or t is BuiltinOp:
                    return False
                if t is str:
                    total += len(value)
                continue
            seen = known.get(id(value))
            if seen is not None and seen[0] is value:
                size = seen[1]
            elif initial.get(name) is value:
                size = self.program.fluent_size(name)  # (a document's value holds no operator)
            else:
                measured = Allowance(limit)  # (one value alone past the cap: the walk stops)
                if written_size(value, measured, closures=True, depth=2):
                    return False
                size = measured.spent
            sizes[id(value)] = (value, size)
            total += size
        self._sizes = sizes  # (only values still held: nothing else is kept alive)
        count(total)
        return True

    def _encoded_vars(self) -> Any:
        """``encode(self.vars)``, with each table the state check measured (a list or
        dictionary without operators: ``_sizes``) encoded once, not with every persisted
        turn, since values are never changed in place (§2); a fluent's initial table once
        for the program. The encodings are shared from
        one state to the next: ``to_state``'s result is for writing out, not for changing."""
        measured = self._sizes
        known = self._encodings
        initial = self.program.fluents
        kept: dict[int, tuple[Any, Any]] = {}
        body: dict[str, Any] = {}
        for name, value in self.vars.items():
            if initial.get(name) is value and type(value) in (list, dict):
                body[name] = self.program.fluent_json(name)  # shared by the sessions
                continue
            key = id(value)
            seen = measured.get(key)
            if seen is None or seen[0] is not value:
                body[name] = encode(value)
                continue
            hit = known.get(key)
            encoded = hit[1] if hit is not None and hit[0] is value else encode(value)
            kept[key] = (value, encoded)
            body[name] = encoded
        self._encodings = kept  # (only values still held: nothing else is kept alive)
        return {"$dict": body} if any(k[:1] == "$" for k in body) else body

    def to_state(self) -> dict[str, Any]:
        """The whole session state as plain JSON."""
        return {
            "format": STATE_FORMAT,
            "status": self.status,
            "seed": self.seed,
            **self.snapshot().to_json(self._encoded_vars()),
            "result": encode(self.result),
            "act_seq": self.act_seq,
            "replan": {"needed": self.replan_needed, "from": self.replan_from},
        }

    @classmethod
    def from_state(
        cls,
        program: Program,
        state: dict[str, Any],
        limits: Limits | None = None,
        nlu: Any = None,
        fork_chooser: Callable[[str, list[int], int | None], int | None] | None = None,
    ) -> Session:
        """Resume a session persisted by ``to_state`` (in this or another process)."""
        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise DmplError("not a DMPL session state")
        try:
            s = cls._restore(program, state, limits, nlu)
            s.fork_chooser = fork_chooser
            return s
        except DmplError:
            raise
        except (KeyError, TypeError, ValueError, IndexError) as e:
            raise DmplError(f"this session state does not fit the program: {e}") from e

    @classmethod
    def _restore(
        cls, program: Program, state: dict[str, Any], limits: Limits | None, nlu: Any
    ) -> Session:
        s = cls(program, int(state["seed"]), limits, nlu)
        s.status = state["status"]
        s.restore(MachineState.from_json(state, program))
        s.result = decode(state["result"], program.stmt_at, BUILTINS)
        s.act_seq = int(state["act_seq"])
        s.replan_needed = bool(state["replan"]["needed"])
        s.replan_from = state["replan"]["from"]
        return s
