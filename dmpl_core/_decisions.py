"""Real planning decisions remembered across turns and sessions of one program.

Every session of a policy meets the same few situations at its planning forks (the greeting,
the first question), and each meeting re-ran the whole lookahead: for the cake vendor it was
about a third of a turn. A decision is a function of the fork, the machine's state (the
transposition key of §6.3), the limits and the program, except for what a turn carries
beside the state: the allocation meter (a simulation that would pass ``max_alloc`` from a
fuller meter ends in an error), the random state, the warnings already given this turn, and
the deadline and barge-in (which end the decision rather than change it). So a decision is
remembered only when it did not depend on those: the program draws no random numbers, no
warning was given, the simulation budget was not spent and nothing raised; and it is used
again only when the meter leaves room for the allocation its lookahead reached. A hit then
charges the machine what the decision itself charged it, so what follows in the turn is as
it would have been.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

from ._metered import Allowance, Overflow, written_size

# A remembered decision holds its state's key and its plan trace (the branches' first acts
# among it), so its written size is bounded, and so are the decisions a program keeps and
# those all the programs of a process keep together (a server holds hundreds of programs).
MAX_DECISIONS = 256
MAX_DECISION_CHARS = 16_384
MAX_TOTAL_CHARS = 2_000_000


@dataclass(frozen=True, slots=True)
class Decision:
    """What a real planning fork chose, and what choosing it cost the turn's meters."""

    chosen: int | None
    trace: dict[str, Any]
    alloc_reached: int  # the most any path of the lookahead had built, past the meter at start
    alloc_charged: int  # what the choosing charged the machine itself (conditions, utility)
    work_charged: int


_total_lock = threading.RLock()  # (re-entered when a memo is collected while one adds)
_total = 0  # the written size of every memo's decisions, in this process


def total_chars() -> int:
    """What all the memos of this process hold, written out."""
    return _total


def _count(n: int) -> None:
    global _total
    with _total_lock:
        _total += n


class DecisionMemo:
    """A bounded map from (fork, state key, limits) to a :class:`Decision`; the oldest goes
    first when it is full. Lookups take no lock; a turn in another thread may add meanwhile."""

    __slots__ = ("__weakref__", "_entries", "_lock", "_size")

    def __init__(self) -> None:
        self._entries: dict[Any, tuple[Decision, int]] = {}
        self._lock = threading.Lock()
        self._size = 0

    def get(self, key: Any) -> Decision | None:
        found = self._entries.get(key)
        return None if found is None else found[0]

    def add(self, key: Any, decision: Decision, key_size: int) -> None:
        """Remember ``decision`` unless its trace and its key (``key_size``: what the key holds
        that the program does not, written out) would pass ``MAX_DECISION_CHARS``, or the
        process's memos ``MAX_TOTAL_CHARS``."""
        measured = Allowance(MAX_DECISION_CHARS - key_size)
        try:
            written_size(decision.trace, measured)
        except Overflow:
            return
        size = key_size + measured.spent
        with self._lock:
            entries = self._entries
            if key in entries:
                return
            freed = 0
            if len(entries) >= MAX_DECISIONS:
                freed = entries.pop(next(iter(entries)))[1]
            if _total - freed + size > MAX_TOTAL_CHARS:
                if freed:
                    self._size -= freed
                    _count(-freed)
                return
            entries[key] = (decision, size)
            self._size += size - freed
            _count(size - freed)

    def __len__(self) -> int:
        return len(self._entries)

    def decisions(self) -> list[Decision]:
        return [found[0] for found in list(self._entries.values())]

    @property
    def chars(self) -> int:
        """What its decisions hold, written out: their traces and their keys."""
        return self._size

    def __del__(self) -> None:
        _count(-self._size)


__all__ = ["MAX_DECISIONS", "MAX_DECISION_CHARS", "MAX_TOTAL_CHARS", "Decision", "DecisionMemo",
           "total_chars"]
