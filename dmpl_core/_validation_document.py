"""Document-level checks (§1.1): the keys of a policy document and its non-statement parts."""

from __future__ import annotations

import math
from collections.abc import Collection, Iterator
from typing import Any

from dmpl_core._suggest import did_you_mean, near_miss
from dmpl_core._validation_names import (
    DMPL_VERSION,
    DOCUMENT_KEYS,
    EFFECTS,
    NLU_KEYS,
    STATEMENT_KEYS,
    esc,
)
from dmpl_core._validation_values import describe, json_repr
from dmpl_core._validation_walk import FLUENT, Walker

_REWARD_KEYS = ("if", "reward")
_POINTS_KEYS = ("fluent", "points")
_RULE_KEYS = _REWARD_KEYS + _POINTS_KEYS


def walk_program(doc: Any) -> Walker:
    """Walk a bare statement or a policy document; the walker holds issues and facts."""
    if type(doc) is not dict and isinstance(doc, dict):
        doc = dict(doc)
    if type(doc) is not dict:
        walker = Walker(set())
        walker.error("", "A program must be a JSON object: either a statement such as "
                     '{"@act": "`Hello`"} or a policy document with "dmpl": "1.0" and a '
                     f'"main" statement. This is {describe(doc)}.', code="not_a_program")
        return walker
    if "dmpl" in doc or ("main" in doc and doc.keys().isdisjoint(EFFECTS)):
        return _document(doc)
    walker = Walker(set())
    walker.main_pointer = ""
    walker.root(None, doc, "", 1)
    return walker


def _unknown_keys(w: Walker, obj: dict[Any, Any], allowed: Collection[str],
                  ptr: str) -> Iterator[str]:
    """The string keys of ``obj`` not in ``allowed`` (a key that is not a string is
    reported at ``ptr`` here)."""
    for key in obj:
        if key in allowed:
            continue
        if type(key) is not str:
            w.error(ptr, f"Object keys must be strings, not {describe(key)}.", code="not_json")
            continue
        yield key


def _document(doc: dict[Any, Any]) -> Walker:
    comps = doc.get("components")
    names = {k for k in comps if type(k) is str} if isinstance(comps, dict) else set()
    w = Walker(names)
    if "dmpl" not in doc:
        w.error("", 'This looks like a policy document, but it has no "dmpl" key. Add '
                f'"dmpl": "{DMPL_VERSION}".', '"dmpl": "1.0"', code="missing_key")
    elif doc["dmpl"] != DMPL_VERSION or type(doc["dmpl"]) is not str:
        w.error("/dmpl", f'"dmpl" must be the string "{DMPL_VERSION}" (the language version), '
                f"not {json_repr(doc['dmpl'])}.", DMPL_VERSION, code="bad_version")
    for key in _unknown_keys(w, doc, DOCUMENT_KEYS, ""):
        hint = near_miss(key, DOCUMENT_KEYS)
        extra = ""
        if key in STATEMENT_KEYS:
            extra = (f' "{key}" belongs in a statement: put the program\'s statement under '
                     '"main".')
            hint = None
        w.error("", f'Unknown key "{key}" in this policy document.{did_you_mean(hint)}{extra}'
                + ("" if hint or extra else " A document may have: "
                   + ", ".join(DOCUMENT_KEYS) + "."), hint, code="unknown_key")
    for key in ("name", "description"):
        if key in doc and not isinstance(doc[key], str):
            w.error(f"/{key}", f'"{key}" must be a string, not {describe(doc[key])}.',
                    code="bad_type")
    if "fluents" in doc:
        _fluents(w, doc["fluents"])
    if "utility" in doc:
        _utility(w, doc["utility"])
    if "preferences" in doc:
        _preferences(w, doc["preferences"])
    if "intents" in doc:
        _intents(w, doc["intents"])
    if "nlu" in doc:
        _nlu(w, doc["nlu"])
    if "components" in doc:
        _components(w, comps)
    if "main" in doc:
        w.main_pointer = "/main"
        w.root(None, doc["main"], "/main", 1)
    else:
        w.error("", 'This policy document has no "main" statement: add "main" with the '
                'statement the program runs, for example "main": {"@act": "`Hello`"}.',
                code="missing_main")
    return w


def _object(w: Walker, value: Any, ptr: str, what: str) -> bool:
    if isinstance(value, dict):
        return True
    w.error(ptr, f"{what} must be an object, not {describe(value)}.", code="bad_type")
    return False


def _list(w: Walker, value: Any, ptr: str, what: str) -> bool:
    if isinstance(value, list):
        return True
    w.error(ptr, f"{what} must be a list, not {describe(value)}.", code="bad_type")
    return False


def _fluents(w: Walker, fluents: Any) -> None:
    if not _object(w, fluents, "/fluents", '"fluents" (variable name → starting value)'):
        return
    for name, value in fluents.items():
        if type(name) is not str:
            w.error("/fluents", f"Object keys must be strings, not {describe(name)}.",
                    code="not_json")
            continue
        w.bound.add(name)
        w.data(value, f"/fluents/{esc(name)}", 1)


def _utility(w: Walker, rules: Any) -> None:
    if not _list(w, rules, "/utility", '"utility" (a list of rules)'):
        return
    w.has_utility = w.has_utility or bool(rules)
    for i, rule in enumerate(rules):
        ptr = f"/utility/{i}"
        if not _object(w, rule, ptr, "A utility rule"):
            continue
        for key in rule:
            if key not in _RULE_KEYS:
                hint = near_miss(str(key), _RULE_KEYS)
                w.error(ptr, f'Unknown key "{key}" in this utility rule.{did_you_mean(hint)} '
                        'A rule is {"if": condition, "reward": number} or '
                        '{"fluent": name, "points": [[x, u], ...]}.', hint, code="unknown_key")
        if "reward" in rule:
            for key in _POINTS_KEYS:
                if key in rule:
                    w.error(ptr, f'A rule with "reward" cannot also have "{key}": write two '
                            "rules.", code="mixed_rule")
            if "if" in rule:
                w.value(rule["if"], ptr, "if", 2)
            w.value(rule["reward"], ptr, "reward", 2)
        elif "fluent" in rule or "points" in rule:
            _points_rule(w, rule, ptr)
        else:
            w.error(ptr, 'This utility rule has neither "reward" nor "fluent" and "points". '
                    'Write {"if": condition, "reward": number} or '
                    '{"fluent": name, "points": [[x, u], ...]}.', code="missing_key")


def _points_rule(w: Walker, rule: dict[Any, Any], ptr: str) -> None:
    if "if" in rule:
        w.error(ptr, 'A "fluent"/"points" rule cannot have "if"; use a "reward" rule for '
                "conditions.", code="mixed_rule")
    for key in _POINTS_KEYS:
        if key not in rule:
            w.error(ptr, f'This rule has "{_POINTS_KEYS[1 - _POINTS_KEYS.index(key)]}" but no '
                    f'"{key}".', code="missing_key")
    fluent = rule.get("fluent")
    if "fluent" in rule:
        if not isinstance(fluent, str) or not fluent:
            w.error(f"{ptr}/fluent", '"fluent" must be the name of a variable, not '
                    f"{json_repr(fluent)}.", code="bad_type")
        else:
            w.uses.append((fluent, ptr, "fluent", FLUENT))
    if "points" not in rule:
        return
    points = rule["points"]
    pptr = f"{ptr}/points"
    if type(points) is not list or not points:
        w.error(pptr, '"points" must be a non-empty list of [x, utility] pairs, such as '
                "[[0, 0], [10, 5]].", code="bad_points")
        return
    last: float | None = None
    for j, point in enumerate(points):
        jptr = f"{pptr}/{j}"
        if (type(point) is not list or len(point) != 2
                or not all(_is_num(v) for v in point)):
            w.error(jptr, f"Each point must be a pair of numbers [x, utility], not "
                    f"{json_repr(point)}.", code="bad_points")
            last = None
            continue
        x = point[0]
        if last is not None and x <= last:
            w.error(jptr, f"The x values of \"points\" must increase strictly: {x!r} "
                    f"comes after {last!r}. Sort the points by x and remove repeats.",
                    code="bad_points")
        last = x


def _is_num(v: Any) -> bool:
    return (type(v) is int or type(v) is float) and v == v and v not in (
        float("inf"), float("-inf"))


def _preferences(w: Walker, prefs: Any) -> None:
    if not _list(w, prefs, "/preferences", '"preferences"'):
        return
    w.has_utility = w.has_utility or bool(prefs)
    for i, pref in enumerate(prefs):
        ptr = f"/preferences/{i}"
        if not _object(w, pref, ptr, 'A preference ({"prefer": situation, "over": situation})'):
            continue
        for key in pref:
            if key not in ("prefer", "over"):
                hint = near_miss(str(key), ("prefer", "over"))
                w.error(ptr, f'Unknown key "{key}" in this preference.{did_you_mean(hint)}',
                        hint, code="unknown_key")
        for key in ("prefer", "over"):
            if key not in pref:
                w.error(ptr, f'This preference has no "{key}": write {{"prefer": situation, '
                        '"over": situation}.', code="missing_key")
            elif _object(w, pref[key], f"{ptr}/{key}",
                         f'"{key}" (a situation: variable name → value)'):
                w.data(pref[key], f"{ptr}/{key}", 2)


def _intents(w: Walker, intents: Any) -> None:
    if not _object(w, intents, "/intents", '"intents" (intent label → example utterances)'):
        return
    for label, examples in intents.items():
        if type(label) is not str:
            w.error("/intents", f"Object keys must be strings, not {describe(label)}.",
                    code="not_json")
            continue
        ptr = f"/intents/{esc(label)}"
        if not _list(w, examples, ptr, f'The examples of intent "{label}"'):
            continue
        for j, ex in enumerate(examples):
            if not isinstance(ex, str):
                w.error(f"{ptr}/{j}", "Each example must be a string (something a user might "
                        f"say), not {describe(ex)}.", code="bad_type")


def _nlu(w: Walker, nlu: Any) -> None:
    """``"nlu": {"threshold": t}``: the default classifier's settings (§7.1)."""
    if not isinstance(nlu, dict):
        w.error("/nlu", '"nlu" (the settings of the default classifier) must be an object '
                f'such as {{"threshold": 0.3}}, not {describe(nlu)}.', '{"threshold": 0.3}',
                code="bad_type")
        return
    for key in _unknown_keys(w, nlu, NLU_KEYS, "/nlu"):
        hint = near_miss(key, NLU_KEYS, cutoff=0.5)
        w.error("/nlu", f'Unknown key "{key}" in "nlu".{did_you_mean(hint)} The only setting '
                'are "threshold", the confidence (0 to 1) an utterance needs to get an intent, '
                '"embedding", "char_weight" and "nearest_weight", the shares (0 to 1) of the '
                "similarity's parts.",
                hint, code="unknown_key")
    if "threshold" in nlu:
        _threshold(w, nlu["threshold"])
    for key, meaning, default in _NLU_WEIGHTS:
        if key not in nlu:
            continue
        value = nlu[key]
        ptr = f"/nlu/{key}"
        if type(value) is float and not math.isfinite(value):
            w.not_json(value, ptr)
        elif type(value) not in (int, float) or not 0 <= value <= 1:
            w.error(ptr, f'The NLU "{key}" must be a number from 0 to 1 ({meaning}), not '
                    f"{describe(value)}.", default,
                    code="bad_type" if type(value) not in (int, float) else "bad_threshold")


_NLU_WEIGHTS = (
    ("embedding", "the share of the sentence-embedding reader in the similarity; 0, the "
     "default, reads with characters and words alone", "0.5"),
    ("char_weight", "the share of character n-grams against whole words; default 0.8", "0.8"),
    ("nearest_weight", "the share of an intent's nearest example against its centroid; "
     "default 0.5", "0.5"),
)


def _threshold(w: Walker, value: Any) -> None:
    ptr = "/nlu/threshold"
    if type(value) is float and not math.isfinite(value):
        w.not_json(value, ptr)
        return
    if type(value) is not int and type(value) is not float:
        hint = None
        if isinstance(value, str):
            try:
                number = float(value.strip().rstrip("%"))
            except ValueError:
                number = None
            if number is not None and math.isfinite(number):
                hint = _in_range(number / 100 if value.strip().endswith("%") else number)
        w.error(ptr, 'The NLU "threshold" must be a number from 0 to 1 (the confidence an '
                f"utterance needs to get an intent), not {describe(value)}."
                + (f" Write it as a number: {hint}." if hint is not None else ""),
                hint if hint is not None else "0.3", code="bad_type")
        return
    if not 0 <= value <= 1:
        hint = _in_range(value)
        meant = (f" If you meant {value:g} %, write {hint}." if _percent(value)
                 else f" The nearest allowed value is {hint}.")
        w.error(ptr, f'The NLU "threshold" must be from 0 to 1, but it is {value!r}. '
                "0 gives every utterance its nearest intent, 1 only utterances that match an "
                "example, "
                f"and the default is 0.3.{meant}", hint, code="bad_threshold")


def _in_range(number: float) -> str:
    """A threshold to suggest for ``number``: a percentage read as a share, else clamped."""
    if _percent(number):
        number = number / 100
    return f"{min(1.0, max(0.0, number)):g}"


def _percent(number: float) -> bool:
    """A whole number from 2 to 100 where a share is expected: probably a percentage."""
    return 1 < number <= 100 and float(number).is_integer()


def _components(w: Walker, comps: Any) -> None:
    if not _object(w, comps, "/components", '"components" (component name → statement)'):
        return
    for name, body in comps.items():
        if type(name) is not str:
            w.error("/components", f"Object keys must be strings, not {describe(name)}.",
                    code="not_json")
            continue
        ptr = f"/components/{esc(name)}"
        if not name:
            w.error(ptr, "A component needs a non-empty name.", code="bad_name")
        w.root(name, body, ptr, 1)
