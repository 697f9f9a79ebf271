"""Where a machine stands between two statements, as one object (§5, §6.3, §9.2).

The fields were listed one by one wherever the state was copied (planning's simulation copies
and their adoption), compared (planning's transposition key) or persisted (a session's JSON),
four lists to keep in step. :class:`MachineState` is the one list: ``Machine.snapshot`` takes it
(references, no copying), ``Machine.restore`` puts it back, and ``copy``, ``key``, ``to_json``
and ``from_json`` are the four uses. Values are never mutated in place (§2), so a copy shares
them and duplicates only the containers the machine mutates: the variables, the frames (their
saved variables and cursor stacks) and the ``once`` set.

A session's JSON adds what is not a position: its status, seed, result, act counter and
re-plan flag (``Session.to_state``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .nlu import normalize_text
from .operators import BUILTINS
from .values import decode, encode

if TYPE_CHECKING:
    from ._frozen import FrozenTables
    from .machine import Frame
    from .program import Program

__all__ = ["MachineState"]


class MachineState:
    """The variables, the frames and their paths, the pending statement, the input and the
    return value seen, the ``once`` marks and the random state."""

    __slots__ = (
        "force_pass",
        "frames",
        "inp",
        "input_consumed",
        "input_norm",
        "once",
        "pending",
        "pending_skip",
        "ret_value",
        "ret_visible",
        "rng",
        "vars",
    )

    def __init__(self, vars: dict[str, Any], frames: list[Frame], pending: Any,
                 pending_skip: bool, force_pass: bool, once: set[str],
                 inp: dict[str, Any] | None, input_norm: str | None, input_consumed: bool,
                 ret_visible: bool, ret_value: Any, rng: int) -> None:
        self.vars = vars
        self.frames = frames
        self.pending = pending
        self.pending_skip = pending_skip
        self.force_pass = force_pass
        self.once = once
        self.inp = inp
        self.input_norm = input_norm
        self.input_consumed = input_consumed
        self.ret_visible = ret_visible
        self.ret_value = ret_value
        self.rng = rng

    def copy(self) -> MachineState:
        """An independent state: the mutable containers duplicated, the values shared."""
        return MachineState(dict(self.vars), [f.copy() for f in self.frames], self.pending,
                            self.pending_skip, self.force_pass, set(self.once), self.inp,
                            self.input_norm, self.input_consumed, self.ret_visible,
                            self.ret_value, self.rng)

    def key(self, tables: FrozenTables, measure: bool = False) -> tuple[Any, ...]:
        """Equal for two states of ``tables.program`` from which the machine goes on alike
        (the transposition table, §6.3); with ``measure``, ``tables.size`` then says what the
        key holds beyond the program's own tables. The pending statement is left out: a
        decision's key names its fork. The random state counts only for a program that draws
        random numbers."""
        tables.begin(measure)
        try:
            frames = tuple(
                (
                    f.component,
                    None if f.saved is None else tables.variables(f.saved),
                    None if f.saved_once is None else frozenset(f.saved_once),
                    tuple((c[0], c[1].sid, c[2] if len(c) > 2 else -1) for c in f.stack),
                    f.in_pass,
                    f.progress,
                    tables.value(f.args),
                )
                for f in self.frames
            )
            inp = self.inp
            return (
                tables.variables(self.vars),
                frames,
                frozenset(self.once),
                None if inp is None else tables.value(inp),
                self.input_consumed,
                self.ret_visible,
                tables.value(self.ret_value),
                self.rng if tables.program.uses_random else 0,
                self.force_pass,
            )
        finally:
            tables.end()

    def to_json(self, vars_json: Any = None) -> dict[str, Any]:
        """Plain JSON, in the fields of the persisted session format (``dmpl-session/1``);
        ``vars_json``: the variables already encoded (``Session`` remembers tables')."""
        from .machine import CURSOR_NAMES

        return {
            "rng": self.rng,
            "vars": encode(self.vars) if vars_json is None else vars_json,
            "frames": [
                {
                    "component": f.component,
                    "saved": None if f.saved is None else encode(f.saved),
                    "saved_once": None if f.saved_once is None else sorted(f.saved_once),
                    "args": encode(f.args),
                    "stack": [[CURSOR_NAMES[c[0]], c[1].pointer, *c[2:]] for c in f.stack],
                    "in_pass": f.in_pass,
                    "progress": f.progress,
                }
                for f in self.frames
            ],
            "pending": None if self.pending is None else self.pending.pointer,
            "pending_skip_if": self.pending_skip,
            "force_pass": self.force_pass,
            "once": sorted(self.once),
            "input": self.inp,
            "input_consumed": self.input_consumed,
            "return": {"visible": self.ret_visible, "value": encode(self.ret_value)},
        }

    @classmethod
    def from_json(cls, data: dict[str, Any], program: Program) -> MachineState:
        """The state ``to_json`` wrote, resolved against ``program``. Raises ``KeyError``,
        ``TypeError``, ``ValueError`` or ``IndexError`` when it does not fit."""
        from .machine import CURSOR_NAMES, Frame

        stmt = program.stmt_at
        frames = []
        for fs in data["frames"]:
            comp = fs["component"]
            root = program.main if comp is None else program.components[comp]
            saved = None if fs["saved"] is None else decode(fs["saved"], stmt, BUILTINS)
            f = Frame(comp, root, saved, decode(fs["args"], stmt, BUILTINS))
            # §10.5; a state saved before once-per-run has none (the run then keeps the set)
            saved_once = fs.get("saved_once")
            f.saved_once = None if saved_once is None else set(saved_once)
            f.stack = [[CURSOR_NAMES.index(c[0]), stmt(c[1]), *c[2:]] for c in fs["stack"]]
            f.in_pass = bool(fs["in_pass"])
            f.progress = bool(fs["progress"])
            frames.append(f)
        inp = data["input"]
        text = inp.get("text") if inp else None
        return cls(
            decode(data["vars"], stmt, BUILTINS),
            frames,
            None if data["pending"] is None else stmt(data["pending"]),
            bool(data["pending_skip_if"]),
            bool(data["force_pass"]),
            set(data["once"]),
            inp,
            normalize_text(text) if isinstance(text, str) else None,
            bool(data["input_consumed"]),
            bool(data["return"]["visible"]),
            decode(data["return"]["value"], stmt, BUILTINS),
            int(data["rng"]),
        )
