"""Expressions (§2.2–§2.4) compiled once into Python closures over the running machine."""

from __future__ import annotations

import operator
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from .errors import DmplError, DmplRuntimeError
from .operators import BUILTINS, CONTEXTUAL, MAX_INT_BITS, BuiltinOp, check_arity
from .values import truthy

if TYPE_CHECKING:
    from .machine import Machine

Expr = Callable[["Machine"], Any]
# Folded constants stay small so that a session's own max_collection still applies at run time.
_FOLD_LIMIT = 16


class _FoldContext:
    """A stand-in context for evaluating constant sub-expressions at compile time."""

    env: dict[str, Any] = {}  # noqa: RUF012 - never written
    max_collection = _FOLD_LIMIT

    def apply(self, op: Any, args: list[Any]) -> Any:
        raise DmplError("not constant")

    def charge(self, n: int) -> None:
        """Folded constants are at most _FOLD_LIMIT long: nothing to count."""

    def work(self, n: int) -> None:
        """As ``charge``."""

    def rand_below(self, n: int) -> int:
        raise DmplError("not constant")

    def input_matches(self, with_arg: bool, x: Any) -> bool:
        raise DmplError("not constant")

    def return_matches(self, with_arg: bool, x: Any) -> bool:
        raise DmplError("not constant")


_FOLD = _FoldContext()


def is_literal(s: str) -> bool:
    return len(s) >= 2 and s[0] == "`" and s[-1] == "`"


class Compiled:
    """A compiled expression: the closure and, when known at compile time, its constant value."""

    __slots__ = ("const", "fn", "is_const")

    def __init__(self, fn: Expr, is_const: bool = False, const: Any = None) -> None:
        self.fn = fn
        self.is_const = is_const
        self.const = const


def _constant(v: Any) -> Compiled:
    return Compiled(lambda m: v, True, v)


def compile_expr(node: Any, pointer: str = "") -> Compiled:
    """``pointer`` is where ``node`` sits in the document: a failing call names it (``at``)."""
    t = type(node)
    if t is str:
        return _compile_string(node)
    if node is None or t is bool or t is int or t is float:
        return _constant(node)
    if t is dict:
        return _compile_dict(node, pointer)
    if t is list:
        if not node:
            raise DmplError("empty call")
        return _compile_call(node, pointer)
    raise DmplError(f"not a JSON value: {node!r}")


def _locate(e: DmplRuntimeError, pointer: str) -> None:
    if e.at is None:
        e.at = pointer


def _compile_string(s: str) -> Compiled:
    if is_literal(s):
        return _constant(s[1:-1])
    op = BUILTINS.get(s)
    if op is not None:
        return _constant(op)
    if s == "_args":
        return Compiled(lambda m: m.frames[-1].args)
    if s == "_input":
        return Compiled(lambda m: m.input_view())
    if s == "_nlu":
        return Compiled(_nlu)
    if s == "_confidence":
        return Compiled(lambda m: m.input_confidence())
    if s == "_return":
        return Compiled(lambda m: m.ret_value if m.ret_visible else None)
    name = s

    def symbol(m: Machine) -> Any:
        try:
            return m.env[name]
        except KeyError:
            return m.unbound(name)

    return Compiled(symbol)


def _nlu(m: Machine) -> Any:
    """§10.2: the visible input's intent when it has one, else its text; null without one."""
    inp = m.input_view()
    if inp is None:
        return None
    intent = inp.get("intent")
    return intent if intent is not None else inp.get("text")


def _compile_dict(node: dict[str, Any], pointer: str) -> Compiled:
    items: list[tuple[bool, str, Compiled, Compiled]] = []
    for k, v in node.items():
        here = f"{pointer}/{_escape(k)}"
        if is_literal(k):
            items.append((True, k[1:-1], _constant(k[1:-1]), compile_expr(v, here)))
        else:
            items.append((False, k, _compile_string(k), compile_expr(v, here)))
    if all(lit and val.is_const for lit, _, _, val in items):
        return _constant({key: val.const for _, key, _, val in items})
    parts = [(lit, key, kf.fn, val.fn) for lit, key, kf, val in items]

    def build(m: Machine) -> Any:
        out: dict[str, Any] = {}
        for lit, key, kf, vf in parts:
            if not lit:
                key = kf(m)
                if type(key) is not str:
                    raise DmplRuntimeError("type_error", "a dictionary key must be a string")
            out[key] = vf(m)
        return out

    return Compiled(build)


def _static_op(head: Any) -> BuiltinOp | None:
    if type(head) is str:
        name = head[1:-1] if is_literal(head) else head
        return BUILTINS.get(name)
    return None


def _escape(token: str) -> str:
    return token.replace("~", "~0").replace("/", "~1")


def _compile_call(node: list[Any], pointer: str) -> Compiled:
    head = node[0]
    args = [compile_expr(a, f"{pointer}/{i}") for i, a in enumerate(node[1:], 1)]
    op = _static_op(head)
    if op is None:
        return _compile_dynamic_call(head, args, pointer)
    n = len(args)
    try:
        check_arity(op, n)
    except DmplRuntimeError as e:
        err = e

        def bad_arity(m: Machine) -> Any:
            e = DmplRuntimeError(err.code, err.message)
            e.at = pointer
            raise e

        return Compiled(bad_arity)
    if op.name in ("&&", "||"):
        return Compiled(_logical(op.name == "&&", [a.fn for a in args]))
    if op.name not in CONTEXTUAL and all(a.is_const for a in args):
        try:
            v = op.fn(_FOLD, [a.const for a in args])
        except DmplError:
            pass
        else:
            if type(v) not in (list, str, dict) or len(v) <= _FOLD_LIMIT:
                return _constant(v)
    return Compiled(_call(op, [a.fn for a in args], pointer))


def _logical(conjunction: bool, fs: list[Expr]) -> Expr:
    """``&&`` / ``||``: short-circuit, true or false. Two operands, the usual case in
    conditions, skip the generator."""
    if len(fs) == 2:
        f0, f1 = fs
        if conjunction:
            return lambda m: truthy(f0(m)) and truthy(f1(m))
        return lambda m: truthy(f0(m)) or truthy(f1(m))
    if conjunction:
        return lambda m: all(truthy(f(m)) for f in fs)
    return lambda m: any(truthy(f(m)) for f in fs)


def _call(op: BuiltinOp, fs: list[Expr], pointer: str) -> Expr:
    """The closure of one call; an error inside it is located at ``pointer`` (a try costs nothing
    until something raises, so the hot path pays no more than before)."""
    fn = op.fn
    n = len(fs)
    if n == 2:
        fast = _FAST_BINARY.get(op.name)
        if fast is not None:
            return fast(fn, fs[0], fs[1], pointer)
    if n == 0:

        def call0(m: Machine) -> Any:
            try:
                return fn(m, [])
            except DmplRuntimeError as e:
                _locate(e, pointer)
                raise

        return call0
    if n == 1:
        a0 = fs[0]

        def call1(m: Machine) -> Any:
            try:
                return fn(m, [a0(m)])
            except DmplRuntimeError as e:
                _locate(e, pointer)
                raise

        return call1
    if n == 2:
        b0, b1 = fs

        def call2(m: Machine) -> Any:
            try:
                return fn(m, [b0(m), b1(m)])
            except DmplRuntimeError as e:
                _locate(e, pointer)
                raise

        return call2
    if n == 3:
        c0, c1, c2 = fs

        def call3(m: Machine) -> Any:
            try:
                return fn(m, [c0(m), c1(m), c2(m)])
            except DmplRuntimeError as e:
                _locate(e, pointer)
                raise

        return call3

    def calln(m: Machine) -> Any:
        try:
            return fn(m, [f(m) for f in fs])
        except DmplRuntimeError as e:
            _locate(e, pointer)
            raise

    return calln


_INT_LIMIT = 1 << MAX_INT_BITS


_GENERAL = object()
"""What a fast binary operation returns for operands it does not take."""


def _fast_binary(fast: Callable[[Any, Any], Any]) -> Callable[[Any, Expr, Expr, str], Expr]:
    """A binary operator whose common operands ``fast`` computes without the general path;
    ``fast`` returns ``_GENERAL`` for the others, which the operator's own function takes."""

    def make(fn: Any, a0: Expr, a1: Expr, pointer: str) -> Expr:
        def binary(m: Machine) -> Any:
            try:
                x = a0(m)
                y = a1(m)
                r = fast(x, y)
                return fn(m, [x, y]) if r is _GENERAL else r
            except DmplRuntimeError as e:
                _locate(e, pointer)
                raise

        return binary

    return make


def _arith(py_op: Callable[[Any, Any], Any]) -> Callable[[Any, Any], Any]:
    """Integer arithmetic inside the integer bound."""

    def fast(x: Any, y: Any) -> Any:
        if type(x) is int and type(y) is int:
            r = py_op(x, y)
            if -_INT_LIMIT < r < _INT_LIMIT:
                return r
        return _GENERAL

    return fast


def _equality(py_op: Callable[[Any, Any], bool]) -> Callable[[Any, Any], Any]:
    """``==`` / ``!=`` of two scalars: same-typed ints, strings or booleans, or a null on
    either side (null equals only null, §2.6), as ``values.equal`` says; numbers of two
    types, lists and dictionaries take the general path."""

    def fast(x: Any, y: Any) -> Any:
        t = type(x)
        if t is type(y):
            if t is str or t is int or t is bool or x is None:
                return py_op(x, y)
        elif x is None or y is None:
            return py_op(x is None, y is None)
        return _GENERAL

    return fast


def _ordering(py_op: Callable[[Any, Any], bool]) -> Callable[[Any, Any], Any]:
    """Comparisons of two ints or two strings."""

    def fast(x: Any, y: Any) -> Any:
        t = type(x)
        if (t is int or t is str) and type(y) is t:
            return py_op(x, y)
        return _GENERAL

    return fast


_FAST_BINARY: dict[str, Callable[[Any, Expr, Expr, str], Expr]] = {
    "+": _fast_binary(_arith(operator.add)),
    "-": _fast_binary(_arith(operator.sub)),
    "*": _fast_binary(_arith(operator.mul)),
    "==": _fast_binary(_equality(operator.eq)),
    "!=": _fast_binary(_equality(operator.ne)),
    "<": _fast_binary(_ordering(operator.lt)),
    "<=": _fast_binary(_ordering(operator.le)),
    ">": _fast_binary(_ordering(operator.gt)),
    ">=": _fast_binary(_ordering(operator.ge)),
}


def _compile_dynamic_call(head: Any, args: list[Compiled], pointer: str) -> Compiled:
    head_fn: Expr
    if type(head) is str:
        name = head[1:-1] if is_literal(head) else head

        def lookup(m: Machine) -> Any:
            try:
                return m.env[name]
            except KeyError:
                raise DmplRuntimeError(
                    "name_error", f"{name!r} is not an operator: nothing by that name is defined"
                ) from None

        head_fn = lookup
    else:
        head_fn = compile_expr(head, f"{pointer}/0").fn
    fs = [a.fn for a in args]

    def dynamic(m: Machine) -> Any:
        try:
            return m.apply(head_fn(m), [f(m) for f in fs])
        except DmplRuntimeError as e:
            _locate(e, pointer)
            raise

    return Compiled(dynamic)
