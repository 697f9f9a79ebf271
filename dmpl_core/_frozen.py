"""The frozen forms of the tables a machine's variables hold, for its situation keys (§6.3).

A situation key freezes every variable (``values.freeze``), and planning makes one at every
real decision and every simulated fork. Values are never changed in place (§2), so a table's
frozen form is taken once while the machine holds it, and a fluent's initial table once for
the program. Without that, a policy keeping a large table paid for freezing it at every
decision, outside every budget: a 90 000-element list made a turn of decisions run 9 s past
its 5 s ``max_ms``. Each key also measures what it holds beyond the program's own tables
(``size``), which is what a remembered decision would keep (``_decisions``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ._decisions import MAX_DECISION_CHARS
from ._metered import Allowance, Overflow, written_size
from .errors import DmplRuntimeError
from .values import Closure, freeze

if TYPE_CHECKING:
    from .program import Program

__all__ = ["FrozenTables"]


class FrozenTables:
    """``freeze`` for the variables of one machine's states (its simulations share it)."""

    __slots__ = ("_held", "_next", "measure", "program", "size")

    def __init__(self, program: Program) -> None:
        self.program = program
        self._held: dict[int, tuple[Any, Any, int | None]] = {}  # id → (table, frozen, size)
        self._next: dict[int, tuple[Any, Any, int | None]] = {}
        self.measure = False
        self.size = 0

    def begin(self, measure: bool) -> None:
        """Start a key: what it freezes is kept for the next, and only that; with ``measure``
        its ``size`` is counted too (a simulation's keys need none)."""
        self._next = {}
        self.measure = measure
        self.size = 0

    def end(self) -> None:
        self._held = self._next  # (only tables still held: nothing else is kept alive)
        self._next = {}

    def variables(self, variables: dict[str, Any]) -> Any:
        """``freeze(variables)``, its tables frozen once while they are held."""
        initial = self.program.fluents
        held = self._held
        kept = self._next
        measure = self.measure
        parts = []
        size = 0
        for name, value in variables.items():
            t = type(value)
            if t is list or t is dict:
                if initial.get(name) is value:
                    frozen = self.program.fluent_key(name)
                else:
                    key = id(value)
                    seen = kept.get(key) or held.get(key)
                    if seen is None or seen[0] is not value:
                        seen = (value, freeze(value), None)
                    if measure:
                        written = seen[2]
                        if written is None:
                            written = _written(value)
                            seen = (value, seen[1], written)
                        size += written + len(name)
                    kept[key] = seen
                    frozen = seen[1]
            else:
                frozen = freeze(value)
                if measure:
                    size += len(name) + _written(value)
            parts.append((name, frozen))
        parts.sort()
        self.size += size
        return ("d", *parts)

    def value(self, v: Any) -> Any:
        """``freeze(v)`` for a value that is not a variable (the input, a return value)."""
        if self.measure:
            self.size += _written(v)
        return freeze(v)


def _written(v: Any) -> int:
    """``v``'s written size, up to just past what a remembered decision may hold: a table is
    measured once while it is held, but the input and a return value with every key."""
    t = type(v)
    if t is not list and t is not dict and t is not Closure:
        return len(v) if t is str else 1
    measured = Allowance(MAX_DECISION_CHARS)
    try:
        written_size(v, measured, closures=True)
    except (Overflow, DmplRuntimeError):
        return MAX_DECISION_CHARS + 1
    return measured.spent
