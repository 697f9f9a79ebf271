"""Fork schemes (§6.2, §10.1): greedy, depth, mcts, random, with model and idle beside.

Every scheme error points at the scheme itself: a scheme is one value, read whole.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

from dmpl_core._suggest import did_you_mean, near_miss
from dmpl_core._validation_names import MCTS_KEYS, SCHEME_KEYS, SCHEME_OPTIONS
from dmpl_core._validation_values import describe, json_repr


class Walker(Protocol):
    """Where scheme problems go: the validator's walker, or the run-time collector."""

    def error(self, pointer: str, message: str, suggestion: str | None = None,
              code: str = "invalid") -> None: ...


def check_scheme(w: Walker, sch: Any, ptr: str) -> bool:
    """Check a fork scheme (§6.2, §10.1); true when it is greedy.

    ``sch`` is the plain object, or the value of a constant scheme expression; the runtime
    checks the value of any other scheme expression with this too (``SchemeProblems``)."""
    if type(sch) is not dict:
        w.error(ptr, "\"scheme\" must be an object such as {\"greedy\": true} or "
                f"{{\"depth\": 3}}, not {describe(sch)}.", code="bad_scheme")
        return False
    for key in sch:
        if key not in SCHEME_KEYS and key not in SCHEME_OPTIONS:
            hint = near_miss(str(key), (*SCHEME_KEYS, *SCHEME_OPTIONS), cutoff=0.5)
            w.error(ptr, f'Unknown scheme "{key}".{did_you_mean(hint)} A scheme is one of '
                    '{"greedy": true}, {"depth": d}, {"mcts": {"iterations": k, '
                    '"depth": d}} or {"random": true}; "model" and "idle" may stand beside '
                    '"depth" (and "idle" beside "mcts").', hint, code="bad_scheme")
            return False
    kinds = [k for k in sch if k in SCHEME_KEYS]
    if len(kinds) != 1:
        what = "names no strategy" if not kinds else "has several strategies"
        w.error(ptr, f"\"scheme\" {what}: give exactly one of greedy, depth, mcts, "
                "random, for example {\"depth\": 3}.", code="bad_scheme")
        return False
    key = kinds[0]
    val = sch[key]
    options = [k for k in sch if k in SCHEME_OPTIONS]
    allowed = {"depth": ("model", "idle"), "mcts": ("idle",)}.get(key, ())
    for option in options:
        if option not in allowed:
            where = "alone" if not allowed else "beside " + " and ".join(f'"{a}"' for a in allowed)
            w.error(ptr, f'"{option}" cannot stand beside "{key}": "{key}" takes '
                    + ("no other setting." if not allowed else f"only {where}."),
                    code="bad_scheme")
            return False
    if "idle" in sch and type(sch["idle"]) is not bool:
        w.error(ptr, f'"idle" is true or false, not {json_repr(sch["idle"])}.',
                code="bad_scheme")
    if "model" in sch:
        _model(w, sch["model"], ptr)
    if key in ("greedy", "random"):
        if val is not True:
            w.error(ptr, f'Write {{"{key}": true}}; "{key}" only takes true, not '
                    f"{json_repr(val)}.",
                    code="bad_scheme")
        return key == "greedy"
    if key == "depth":
        if type(val) is not int or val < 0:
            w.error(ptr, 'The lookahead "depth" must be a whole number of at least 0 (0 picks '
                    f"a branch at random), not {json_repr(val)}.", code="bad_scheme")
        return False
    _mcts(w, val, ptr)
    return False


def _model(w: Walker, model: Any, ptr: str) -> None:
    """§10.1: ``model`` is a list of preference pairs ``[preferred, other]`` of situations."""
    if type(model) is not list or not model:
        w.error(ptr, '"model" must be a non-empty list of preference pairs such as '
                f'[[{{"x": 0}}, {{"x": 10}}]] (x = 0 preferred over x = 10), not '
                f"{describe(model)}.", code="bad_scheme")
        return
    for i, pair in enumerate(model):
        if (type(pair) is not list or len(pair) != 2
                or not all(type(side) is dict for side in pair)):
            w.error(ptr, f'"model" pair {i} must be two situations [preferred, other], each '
                    f'a dictionary of variable values, not {json_repr(pair)}.',
                    code="bad_scheme")
            return


def _mcts(w: Walker, val: Any, ptr: str) -> None:
    if type(val) is not dict:
        w.error(ptr, "\"mcts\" takes an object such as {\"iterations\": 200, "
                f"\"depth\": 4}}, not {describe(val)}.", code="bad_scheme")
        return
    for key in val:
        if key not in MCTS_KEYS:
            hint = near_miss(str(key), MCTS_KEYS, cutoff=0.5)
            w.error(ptr, f'Unknown "mcts" setting "{key}".{did_you_mean(hint)} The '
                    "settings are iterations, depth, time_ms and exploration.", hint,
                    code="bad_scheme")
    for key in ("iterations", "depth"):
        if key not in val:
            w.error(ptr, f'"mcts" needs "{key}" (a whole number of at least 1).',
                    code="bad_scheme")
        else:
            _positive_int(w, val[key], ptr, f'"mcts" "{key}"')
    if "time_ms" in val and not (_is_number(val["time_ms"]) and val["time_ms"] > 0):
        w.error(ptr, '"time_ms" must be a number of milliseconds above 0.',
                code="bad_scheme")
    if "exploration" in val and not (_is_number(val["exploration"])
                                     and val["exploration"] >= 0):
        w.error(ptr, '"exploration" must be a number of at least 0.',
                code="bad_scheme")

def _positive_int(w: Walker, val: Any, ptr: str, what: str) -> None:
    if type(val) is not int or val < 1:
        w.error(ptr, f"{what} must be a whole number of at least 1, not "
                f"{json_repr(val)}.", code="bad_scheme")


def _is_number(v: Any) -> bool:
    return type(v) is int or (type(v) is float and math.isfinite(v))
