"""Walks over values whose cost is counted (§2.8): a value may share one list many times over, so
its written-out size can be far larger than anything an operator built; every walk here pays for
each container it opens before it opens it, and the meter stops it."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .errors import DmplRuntimeError
from .values import BuiltinOp, Closure, closures_equal, equal

Meter = Callable[[int], None]
# Values written out (acts, to_str, the session state) nest at most this deep, as documents do.
MAX_VALUE_DEPTH = 100


def deep_equal(a: Any, b: Any, work: Meter) -> bool:
    """``values.equal`` with every list and dictionary compared paid for through ``work``."""
    ta = type(a)
    if ta is not type(b) or (ta is not list and ta is not dict):
        return equal(a, b)
    if a is b:
        return True
    if len(a) != len(b):
        return False
    work(len(a))
    if ta is list:
        for x, y in zip(a, b, strict=True):
            tx = type(x)
            if tx is list or tx is dict:
                if not deep_equal(x, y, work):
                    return False
            elif not equal(x, y):
                return False
        return True
    if a.keys() != b.keys():
        return False
    for k, v in a.items():
        w = b[k]
        tv = type(v)
        if tv is list or tv is dict:
            if not deep_equal(v, w, work):
                return False
        elif tv is Closure and type(w) is Closure:
            if not closures_equal(v, w):
                return False
        elif not equal(v, w):
            return False
    return True


class Overflow(Exception):
    """An :class:`Allowance` was passed: the walk it paid for stops."""


class Allowance:
    """A meter with ``limit`` to spend, for a walk that should stop as soon as it passes
    (``Overflow``), so that what it measures is never expanded further than that."""

    __slots__ = ("left", "limit")

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.left = limit

    def __call__(self, n: int) -> None:
        left = self.left - n
        self.left = left
        if left < 0:
            raise Overflow

    @property
    def spent(self) -> int:
        return self.limit - self.left


def written_size(v: Any, charge: Meter, closures: bool = False, depth: int = 0) -> bool:
    """Pay for every element of ``v`` as it would be written out; True if it holds an operator.

    A value nested more than ``MAX_VALUE_DEPTH`` levels is a ``limit_error``: a reader of the
    written JSON (the service's serialiser, a browser) could not take it back. With
    ``closures`` the captured bindings of each closure are paid for too (once per closure: a
    closure's bindings hold the closure itself), as a session state writes them. ``depth``:
    how deep ``v`` itself sits in what is written."""
    has_op = False
    seen: set[int] = set()
    todo: list[tuple[Any, int]] = [(v, depth)]
    while todo:
        x, depth = todo.pop()
        t = type(x)
        if t is list or t is dict:
            if depth >= MAX_VALUE_DEPTH:
                raise DmplRuntimeError(
                    "limit_error", f"a value nested more than {MAX_VALUE_DEPTH} levels deep"
                )
            charge(len(x) + 1)
            if t is list:
                todo.extend((y, depth + 1) for y in x)
            else:
                for k, y in x.items():
                    charge(len(k))
                    todo.append((y, depth + 1))
        elif t is str:
            charge(len(x))
        elif t is Closure:
            has_op = True
            if closures and id(x) not in seen:
                seen.add(id(x))
                charge(len(x.params) + 1)
                todo.append((x.env, depth))
        elif t is BuiltinOp:
            has_op = True
    return has_op


__all__ = ["MAX_VALUE_DEPTH", "Allowance", "Meter", "Overflow", "deep_equal", "written_size"]
