"""Fork schemes (§6.2): greedy, depth, mcts, random; nothing else.

Every scheme error points at the scheme itself: a scheme is one value, read whole.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from dmpl_core._suggest import did_you_mean, near_miss
from dmpl_core._validation_names import MCTS_KEYS, SCHEME_KEYS
from dmpl_core._validation_values import describe, json_repr

if TYPE_CHECKING:
    from dmpl_core._validation_walk import Walker


def check_scheme(w: Walker, sch: Any, ptr: str) -> bool:
    """Check a fork scheme (§6.2); true when it is greedy."""
    if type(sch) is not dict:
        w.error(ptr, "\"scheme\" must be an object such as {\"greedy\": true} or "
                f"{{\"depth\": 3}}, not {describe(sch)}.", code="bad_scheme")
        return False
    keys = list(sch)
    if len(keys) != 1:
        what = "is empty" if not keys else "has several keys"
        w.error(ptr, f"\"scheme\" {what}: give exactly one of greedy, depth, mcts, "
                "random, for example {\"depth\": 3}.", code="bad_scheme")
        return False
    key = keys[0]
    val = sch[key]
    if key not in SCHEME_KEYS:
        hint = near_miss(str(key), SCHEME_KEYS, cutoff=0.5)
        w.error(ptr, f'Unknown scheme "{key}".{did_you_mean(hint)} A scheme is one of '
                '{"greedy": true}, {"depth": d}, {"mcts": {"iterations": k, '
                '"depth": d}} or {"random": true}.', hint, code="bad_scheme")
        return False
    if key in ("greedy", "random"):
        if val is not True:
            w.error(ptr, f'Write {{"{key}": true}}; "{key}" only takes true, not '
                    f"{json_repr(val)}.",
                    code="bad_scheme")
        return key == "greedy"
    if key == "depth":
        _positive_int(w, val, ptr, 'The lookahead "depth"')
        return False
    _mcts(w, val, ptr)
    return False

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
