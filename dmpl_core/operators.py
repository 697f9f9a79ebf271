"""The built-in operator table (§2.6): exact types, exact errors.

Every operator pays for what it builds (``m.charge``: elements and characters, against the turn's
``max_alloc``) and for what it scans (``m.work``), once per call and before the loop, so its cost
stays proportional to what it paid: the meters then stop any program in bounded time and memory.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol

from ._metered import deep_equal, written_size
from .errors import DmplRuntimeError
from .values import BuiltinOp, Closure, check_number, describe, to_str, truthy


class Context(Protocol):
    """What an operator may ask of the running machine."""

    env: dict[str, Any]
    max_collection: int

    def apply(self, op: Any, args: list[Any]) -> Any: ...
    def charge(self, n: int) -> None: ...
    def work(self, n: int) -> None: ...
    def rand_below(self, n: int) -> int: ...
    def input_matches(self, with_arg: bool, x: Any) -> bool: ...
    def return_matches(self, with_arg: bool, x: Any) -> bool: ...


OpFn = Callable[[Context, list[Any]], Any]
BUILTINS: dict[str, BuiltinOp] = {}
# Integers beyond this many bits are a limit_error: a doubling loop must not eat the machine.
MAX_INT_BITS = 4096


def _type_error(op: str, msg: str) -> DmplRuntimeError:
    return DmplRuntimeError("type_error", f"{op}: {msg}")


def _num(op: str, v: Any) -> int | float:
    t = type(v)
    if t is int or t is float:
        return v
    raise _type_error(op, f"expected a number, got {describe(v)}")


def _int(op: str, v: Any) -> int:
    if type(v) is int:
        return v
    if type(v) is float and v.is_integer():
        return int(v)
    raise _type_error(op, f"expected an integer, got {describe(v)}")


def _list(op: str, v: Any) -> list[Any]:
    if type(v) is list:
        return v
    raise _type_error(op, f"expected a list, got {describe(v)}")


def _checked(m: Context, v: Any) -> Any:
    t = type(v)
    if t is int:
        if v.bit_length() > MAX_INT_BITS:
            raise DmplRuntimeError("limit_error", "the number is too large")
    elif t is float:
        check_number(v)
    elif t is list or t is str:
        n = len(v)
        if n > m.max_collection:
            raise DmplRuntimeError(
                "limit_error", f"a {'list' if t is list else 'string'} longer than {m.max_collection}"
            )
        m.charge(n)
    return v


def _bounded_text(m: Context, v: Any) -> None:
    """Refuse to write out a list or dictionary whose text could not be a string at all."""
    left = m.max_collection

    def count(n: int) -> None:
        nonlocal left
        left -= n
        if left < 0:
            raise DmplRuntimeError("limit_error", f"to_str: a string longer than {m.max_collection}")

    if written_size(v, count):
        raise _type_error("to_str", "cannot show an operator")


def register(name: str, arity: tuple[int, int | None]) -> Callable[[OpFn], OpFn]:
    def deco(fn: OpFn) -> OpFn:
        BUILTINS[name] = BuiltinOp(name, fn, arity)
        return fn

    return deco


def check_arity(op: BuiltinOp, n: int) -> None:
    lo, hi = op.arity
    if n < lo or (hi is not None and n > hi):
        want = str(lo) if hi == lo else (f"at least {lo}" if hi is None else f"{lo} to {hi}")
        raise _type_error(op.name, f"takes {want} argument(s), got {n}")


# -- arithmetic ---------------------------------------------------------------------------------


@register("to_str", (1, 1))
def _to_str(m: Context, a: list[Any]) -> Any:
    v = a[0]
    if type(v) is list or type(v) is dict:
        _bounded_text(m, v)
    return _checked(m, to_str(v))


@register("+", (1, None))
def _plus(m: Context, a: list[Any]) -> Any:
    if all(type(x) is str for x in a):
        return _checked(m, "".join(a))
    total: int | float = 0
    for x in a:
        total += _num("+", x)
    return _checked(m, total)


@register("-", (1, 2))
def _minus(m: Context, a: list[Any]) -> Any:
    if len(a) == 1:
        return _checked(m, -_num("-", a[0]))
    return _checked(m, _num("-", a[0]) - _num("-", a[1]))


@register("*", (1, None))
def _times(m: Context, a: list[Any]) -> Any:
    total: int | float = 1
    for x in a:
        n = _num("*", x)
        if type(total) is int and type(n) is int and total.bit_length() + n.bit_length() > MAX_INT_BITS:
            raise DmplRuntimeError("limit_error", "the number is too large")
        total *= n
    return _checked(m, total)


def _divisor(op: str, v: Any) -> int | float:
    d = _num(op, v)
    if d == 0:
        raise DmplRuntimeError("zero_division", f"{op}: division by zero")
    return d


@register("/", (2, 2))
def _div(m: Context, a: list[Any]) -> Any:
    x = _num("/", a[0])
    d = _divisor("/", a[1])
    try:
        return _checked(m, float(x) / float(d))
    except OverflowError as e:
        raise DmplRuntimeError("limit_error", "/: the number is too large") from e


@register("//", (2, 2))
def _floordiv(m: Context, a: list[Any]) -> Any:
    return _checked(m, _num("//", a[0]) // _divisor("//", a[1]))


@register("%", (2, 2))
def _mod(m: Context, a: list[Any]) -> Any:
    return _checked(m, _num("%", a[0]) % _divisor("%", a[1]))


@register("to_num", (1, 1))
def _to_num(m: Context, a: list[Any]) -> Any:
    s = a[0]
    if type(s) is not str:
        raise _type_error("to_num", f"expected a string, got {describe(s)}")
    m.work(len(s))
    text = s.strip()
    try:
        return int(text)
    except ValueError:
        pass
    try:
        f = float(text)
    except ValueError as e:
        raise _type_error("to_num", f"{s!r} is not a number") from e
    if not math.isfinite(f):
        raise _type_error("to_num", f"{s!r} is not a finite number")
    return int(f) if f.is_integer() else f


@register("floor", (1, 1))
def _floor(m: Context, a: list[Any]) -> Any:
    return math.floor(_num("floor", a[0]))


@register("pow", (2, 2))
def _pow(m: Context, a: list[Any]) -> Any:
    """§10.3: ``x`` raised to ``y``; an integer when both are integers and ``y >= 0``."""
    x = _num("pow", a[0])
    y = _num("pow", a[1])
    if type(x) is int and type(y) is int and y >= 0:
        # Refuse before computing: 2 ** 10**9 would hold the machine long before any check.
        if x not in (-1, 0, 1) and (abs(x).bit_length() - 1) * y > MAX_INT_BITS:
            raise DmplRuntimeError("limit_error", "pow: the number is too large")
        return _checked(m, x**y)
    try:
        r = math.pow(float(x), float(y))
    except (OverflowError, ValueError, ZeroDivisionError):
        r = math.nan
    if not math.isfinite(r):
        raise _type_error("pow", f"{x!r} to the power {y!r} is not a finite number")
    return r


@register("|", (2, 2))
def _divides(m: Context, a: list[Any]) -> Any:
    x, y = a
    if type(x) not in (int, float) or type(y) not in (int, float) or x == 0:
        return False
    return y % x == 0


# -- collections ----------------------------------------------------------------------------------


@register("len", (1, 1))
def _len(m: Context, a: list[Any]) -> Any:
    x = a[0]
    if type(x) in (list, str, dict):
        return len(x)
    raise _type_error("len", f"expected a list, string or dictionary, got {describe(x)}")


@register("", (0, None))
def _make_list(m: Context, a: list[Any]) -> Any:
    return _checked(m, list(a))


@register("++", (1, None))
def _concat(m: Context, a: list[Any]) -> Any:
    if all(type(x) is list for x in a):
        n = sum(len(x) for x in a)
        if n > m.max_collection:
            raise DmplRuntimeError("limit_error", f"a list longer than {m.max_collection}")
        m.charge(n)
        out: list[Any] = []
        for x in a:
            out.extend(x)
        return out
    if all(type(x) is str for x in a):
        return _checked(m, "".join(a))
    raise _type_error("++", "expected all lists or all strings")


def _range_list(m: Context, start: int, stop: int, step: int) -> list[int]:
    r = range(start, stop, step)
    if len(r) > m.max_collection:
        raise DmplRuntimeError("limit_error", f"a range of {len(r)} elements (limit {m.max_collection})")
    m.charge(len(r))
    return list(r)


@register("range", (2, 3))
def _range(m: Context, a: list[Any]) -> Any:
    start, stop = _int("range", a[0]), _int("range", a[1])
    step = _int("range", a[2]) if len(a) == 3 else 1
    if step == 0:
        raise _type_error("range", "the step cannot be 0")
    return _range_list(m, start, stop, step)


@register("enumFromTo", (2, 2))
def _enum_from_to(m: Context, a: list[Any]) -> Any:
    return _range_list(m, _int("enumFromTo", a[0]), _int("enumFromTo", a[1]) + 1, 1)


@register("map", (2, None))
def _map(m: Context, a: list[Any]) -> Any:
    op = a[0]
    lists = [_list("map", x) for x in a[1:]]
    m.charge(min(len(x) for x in lists))  # the result, paid before any element is built
    return [m.apply(op, list(xs)) for xs in zip(*lists, strict=False)]


@register("foldl", (3, 3))
def _foldl(m: Context, a: list[Any]) -> Any:
    op, acc = a[0], a[1]
    items = _list("foldl", a[2])
    m.work(len(items))
    for x in items:
        acc = m.apply(op, [acc, x])
    return acc


def _sort_key_kind(op: str, items: list[Any]) -> None:
    if all(type(x) in (int, float) for x in items) or all(type(x) is str for x in items):
        return
    raise _type_error(op, "can only sort numbers or strings, not a mixture")


@register("sort", (1, 1))
def _sort(m: Context, a: list[Any]) -> Any:
    items = _list("sort", a[0])
    _sort_key_kind("sort", items)
    m.charge(len(items))
    if items and type(items[0]) is str:  # comparing strings reads them
        m.work(sum(len(x) for x in items))
    return sorted(items)


@register("reverse", (1, 1))
def _reverse(m: Context, a: list[Any]) -> Any:
    items = _list("reverse", a[0])
    m.charge(len(items))
    return items[::-1]


@register("shuffle", (1, 1))
def _shuffle(m: Context, a: list[Any]) -> Any:
    items = list(_list("shuffle", a[0]))
    m.charge(len(items))
    for i in range(len(items) - 1, 0, -1):  # Fisher–Yates over the session RNG (§9.1)
        j = m.rand_below(i + 1)
        items[i], items[j] = items[j], items[i]
    return items


@register("pick", (1, 1))
def _pick(m: Context, a: list[Any]) -> Any:
    items = _list("pick", a[0])
    return items[m.rand_below(len(items))] if items else None


@register("in", (2, 2))
def _in(m: Context, a: list[Any]) -> Any:
    x, c = a
    t = type(c)
    if t is list:
        m.work(len(c))
        return any(deep_equal(x, y, m.work) for y in c)
    if t is str:
        if type(x) is not str:
            raise _type_error("in", f"a substring must be a string, got {describe(x)}")
        m.work(len(c))
        return x in c
    if t is dict:
        return type(x) is str and x in c
    raise _type_error("in", f"expected a list, string or dictionary, got {describe(c)}")


@register("get", (2, 2))
def _get(m: Context, a: list[Any]) -> Any:
    k, c = a
    t = type(c)
    if t is list:
        if type(k) is float and k.is_integer():
            k = int(k)  # 1 and 1.0 are the same JSON number
        if type(k) is not int:
            raise _type_error("get", f"a list index must be an integer, got {describe(k)}")
        return c[k] if 0 <= k < len(c) else None
    if t is dict:
        if type(k) is not str:
            raise _type_error("get", f"a dictionary key must be a string, got {describe(k)}")
        return c.get(k)
    raise _type_error("get", f"expected a list or dictionary, got {describe(c)}")


def _merge_patch(m: Context, target: Any, patch: Any) -> Any:
    if type(patch) is not dict:
        return patch
    out = dict(target) if type(target) is dict else {}
    m.charge(len(out) + len(patch))
    for k, v in patch.items():
        if v is None:
            out.pop(k, None)
        else:
            out[k] = _merge_patch(m, out.get(k), v)
    return out


@register("patch", (2, 2))
def _patch(m: Context, a: list[Any]) -> Any:
    return _merge_patch(m, a[0], a[1])


def _edit(m: Context, d: Any, v: Any, keys: list[Any]) -> Any:
    k = keys[0]
    rest = keys[1:]
    if type(d) is list:
        if type(k) is float and k.is_integer():
            k = int(k)
        if type(k) is not int or not 0 <= k < len(d):
            raise _type_error("edit", f"no element {k!r} in a list of {len(d)}")
        m.charge(len(d))
        out_l = list(d)
        out_l[k] = _edit(m, d[k], v, rest) if rest else v
        return out_l
    if d is None or type(d) is dict:
        if type(k) is not str:
            raise _type_error("edit", f"a dictionary key must be a string, got {describe(k)}")
        out_d = dict(d) if d is not None else {}
        m.charge(len(out_d) + 1)
        out_d[k] = _edit(m, out_d.get(k), v, rest) if rest else v
        return out_d
    raise _type_error("edit", f"cannot edit inside {describe(d)}")


@register("edit", (3, None))
def _edit_op(m: Context, a: list[Any]) -> Any:
    if type(a[0]) not in (list, dict):
        raise _type_error("edit", f"expected a list or dictionary, got {describe(a[0])}")
    return _edit(m, a[0], a[1], a[2:])


@register("from_list", (1, 1))
def _from_list(m: Context, a: list[Any]) -> Any:
    out: dict[str, Any] = {}
    pairs = _list("from_list", a[0])
    m.charge(len(pairs))
    for pair in pairs:
        if type(pair) is not list or len(pair) != 2 or type(pair[0]) is not str:
            raise _type_error("from_list", "expected a list of [key, value] pairs with string keys")
        out[pair[0]] = pair[1]
    return out


# -- comparison and logic -------------------------------------------------------------------------


@register("==", (2, 2))
def _eq(m: Context, a: list[Any]) -> Any:
    return deep_equal(a[0], a[1], m.work)


@register("!=", (2, 2))
def _ne(m: Context, a: list[Any]) -> Any:
    return not deep_equal(a[0], a[1], m.work)


def _ordered(op: str, x: Any, y: Any) -> None:
    tx, ty = type(x), type(y)
    if (tx in (int, float) and ty in (int, float)) or (tx is str and ty is str):
        return
    raise _type_error(op, f"cannot compare {describe(x)} with {describe(y)}")


def _compare(op: str, test: Callable[[Any, Any], bool]) -> None:
    def fn(m: Context, a: list[Any]) -> Any:
        _ordered(op, a[0], a[1])
        return test(a[0], a[1])

    BUILTINS[op] = BuiltinOp(op, fn, (2, 2))


_compare(">", lambda x, y: x > y)
_compare(">=", lambda x, y: x >= y)
_compare("<", lambda x, y: x < y)
_compare("<=", lambda x, y: x <= y)


@register("&&", (0, None))
def _and(m: Context, a: list[Any]) -> Any:
    return all(truthy(x) for x in a)


@register("||", (0, None))
def _or(m: Context, a: list[Any]) -> Any:
    return any(truthy(x) for x in a)


@register("!", (1, 1))
def _not(m: Context, a: list[Any]) -> Any:
    return not truthy(a[0])


# -- the session's view --------------------------------------------------------------------------


@register("input", (0, 1))
def _input(m: Context, a: list[Any]) -> Any:
    return m.input_matches(bool(a), a[0] if a else None)


@register("return", (0, 1))
def _return(m: Context, a: list[Any]) -> Any:
    return m.return_matches(bool(a), a[0] if a else None)


def _exists(m: Context, a: list[Any]) -> Any:
    name = a[0]
    if type(name) is not str:
        raise _type_error("exists", f"expected a name (a string), got {describe(name)}")
    return name in m.env


BUILTINS["?"] = BuiltinOp("?", _exists, (1, 1))
BUILTINS["exists"] = BuiltinOp("exists", _exists, (1, 1))

# Operators whose result depends on more than their arguments: never folded at compile time.
CONTEXTUAL = frozenset({"input", "return", "?", "exists", "pick", "shuffle", "map", "foldl"})
READ_ONLY_SYMBOLS = frozenset({"_args", "_confidence", "_input", "_nlu", "_return"})
BUILTIN_NAMES = frozenset(BUILTINS)

__all__ = [
    "BUILTINS",
    "BUILTIN_NAMES",
    "CONTEXTUAL",
    "READ_ONLY_SYMBOLS",
    "BuiltinOp",
    "Closure",
    "check_arity",
]
