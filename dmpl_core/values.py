"""The value model (§2): JSON values plus operators (built-ins and closures)."""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING, Any

from .errors import DmplRuntimeError

if TYPE_CHECKING:
    from .program import Stmt

_NUMBERS = (int, float)


class BuiltinOp:
    """A built-in operator as a value; its JSON form is ``{"operator": name}``."""

    __slots__ = ("arity", "fn", "name")

    def __init__(self, name: str, fn: Any, arity: tuple[int, int | None]) -> None:
        self.name = name
        self.fn = fn
        self.arity = arity

    def __repr__(self) -> str:
        return f"<operator {self.name}>"


class Closure:
    """An operator made by ``@def``: its statement, parameters and a copy of the environment."""

    __slots__ = ("env", "name", "params", "stmt")

    def __init__(self, stmt: Stmt, name: str, params: tuple[str, ...], env: dict[str, Any]) -> None:
        self.stmt = stmt
        self.name = name
        self.params = params
        self.env = env

    def __repr__(self) -> str:
        return f"<closure {self.name} from {self.stmt.pointer}>"


def is_number(v: Any) -> bool:
    t = type(v)
    return t is int or t is float


def truthy(v: Any) -> bool:
    """§2.5: false, null, 0, "", [] and {} are false."""
    if v is None or v is False:
        return False
    t = type(v)
    if t is bool:
        return True
    if t is int or t is float:
        return v != 0
    if t is str or t is list or t is dict:
        return len(v) > 0
    return True


def equal(a: Any, b: Any) -> bool:
    """Deep equality (§2.6): ``1 == 1.0``; booleans are not numbers; operators by identity."""
    ta = type(a)
    tb = type(b)
    if ta is tb:
        if ta is list:
            return len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b, strict=True))
        if ta is dict:
            return a.keys() == b.keys() and all(equal(v, b[k]) for k, v in a.items())
        if ta is Closure:
            return closures_equal(a, b)
        if ta is BuiltinOp:
            return a is b
        return bool(a == b)
    if ta in _NUMBERS and tb in _NUMBERS:
        return bool(a == b)
    return False


def closures_equal(a: Closure, b: Closure) -> bool:
    """Same ``@def`` over an equal environment; closures inside compare by their ``@def`` (§4.2)."""
    if a is b:
        return True
    if a.stmt is not b.stmt or a.env.keys() != b.env.keys():
        return False
    for k, v in a.env.items():
        w = b.env[k]
        if type(v) is Closure and type(w) is Closure:
            if v.stmt is not w.stmt:
                return False
        elif not equal(v, w):
            return False
    return True


def contains_operator(v: Any) -> bool:
    t = type(v)
    if t is BuiltinOp or t is Closure:
        return True
    if t is list:
        return any(contains_operator(x) for x in v)
    if t is dict:
        return any(contains_operator(x) for x in v.values())
    return False


def to_str(v: Any) -> str:
    """§2.6 ``to_str``: strings unchanged, ``4.0`` → ``"4.0"``, lists and dicts as compact JSON."""
    t = type(v)
    if t is str:
        return str(v)
    if v is None:
        return "null"
    if t is bool:
        return "true" if v else "false"
    if t is int:
        return str(v)
    if t is float:
        return repr(v)
    if t is list or t is dict:
        if contains_operator(v):
            raise DmplRuntimeError("type_error", "to_str cannot show an operator")
        return json.dumps(v, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    raise DmplRuntimeError("type_error", f"to_str cannot show {describe(v)}")


def describe(v: Any) -> str:
    """A value's kind in words, for error messages."""
    t = type(v)
    if v is None:
        return "null"
    if t is bool:
        return "a boolean"
    if t is int or t is float:
        return "a number"
    if t is str:
        return "a string"
    if t is list:
        return "a list"
    if t is dict:
        return "a dictionary"
    if t is BuiltinOp or t is Closure:
        return "an operator"
    return "a value"


def check_number(v: Any) -> None:
    """Reject non-finite floats: they are not JSON numbers."""
    if type(v) is float and not math.isfinite(v):
        raise DmplRuntimeError("limit_error", "the result is not a finite number")


def public_json(v: Any) -> Any:
    """The JSON view of a value: operators as ``{"operator": name}``, closures by their ``@def``."""
    t = type(v)
    if t is list:
        return [public_json(x) for x in v]
    if t is dict:
        return {k: public_json(x) for k, x in v.items()}
    if t is BuiltinOp:
        return {"operator": v.name}
    if t is Closure:
        return {"operator": v.name, "closure": v.stmt.pointer, "params": list(v.params)}
    return v


# -- lossless encoding for the session state (§9.2) -------------------------------------------
# Plain JSON stays as it is. Operators and closures become {"$op": …} / {"$closure": …}; a
# dictionary of the program's own whose keys start with "$" is wrapped as {"$dict": …} so that
# decoding is unambiguous.


_SCALARS = frozenset({str, int, float, bool, type(None)})


def encode(v: Any) -> Any:
    # Scalars are tested inline before recursing: a policy's constant tables (menus,
    # meanings) are encoded with every persisted turn, and the calls were most of it.
    t = type(v)
    if t is list:
        return [x if type(x) in _SCALARS else encode(x) for x in v]
    if t is dict:
        body = {k: x if type(x) in _SCALARS else encode(x) for k, x in v.items()}
        for k in v:
            if k[:1] == "$":
                return {"$dict": body}
        return body
    if t is BuiltinOp:
        return {"$op": v.name}
    if t is Closure:
        return {
            "$closure": {
                "def": v.stmt.pointer,
                "name": v.name,
                "params": list(v.params),
                "env": {k: encode(x) for k, x in v.env.items() if x is not v},
            }
        }
    return v


def decode(v: Any, resolve_stmt: Any, builtins: dict[str, BuiltinOp]) -> Any:
    t = type(v)
    if t is list:
        return [x if type(x) in _SCALARS else decode(x, resolve_stmt, builtins) for x in v]
    if t is dict:
        if len(v) == 1:
            if "$op" in v:
                return builtins[v["$op"]]
            if "$dict" in v:
                return {k: decode(x, resolve_stmt, builtins) for k, x in v["$dict"].items()}
            if "$closure" in v:
                c = v["$closure"]
                env = {k: decode(x, resolve_stmt, builtins) for k, x in c["env"].items()}
                closure = Closure(resolve_stmt(c["def"]), c["name"], tuple(c["params"]), env)
                env[closure.name] = closure
                return closure
        return {k: x if type(x) in _SCALARS else decode(x, resolve_stmt, builtins)
                for k, x in v.items()}
    return v


def freeze(v: Any) -> Any:
    """A hashable key for a value (for merging identical simulated situations)."""
    t = type(v)
    if t is list:
        return ("l", *(freeze(x) for x in v))
    if t is dict:
        return ("d", *sorted((k, freeze(x)) for k, x in v.items()))
    if t is Closure:
        return ("c", id(v.stmt), *sorted((k, id(x.stmt) if type(x) is Closure else freeze(x))
                                          for k, x in v.env.items()))
    if t is BuiltinOp:
        return ("o", v.name)
    if t is float:
        return ("f", v)
    if t is bool:
        return ("b", v)
    return v
