"""The statement and expression walker: structural errors (§3.1) and facts for warnings.

Recursion is bounded by ``MAX_LEVEL`` (each statement and each array or object
inside an expression is one level), so arbitrarily deep input cannot exhaust
the Python stack: the walker stops descending and reports the spot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from dmpl_core._scheme import NOT_CONSTANT, constant_value, is_expression
from dmpl_core._suggest import did_you_mean, near_miss
from dmpl_core._validation_names import (
    EFFECT_ORDER,
    EFFECTS,
    FLAGS,
    MAX_LEVEL,
    META,
    MODIFIERS,
    PREDEFINED,
    REQUIRED_MODIFIER,
    SCHEME_KEYS,
    STATEMENT_KEYS,
    esc,
    is_literal,
)
from dmpl_core._validation_scheme import check_scheme
from dmpl_core._validation_values import describe
from dmpl_core.errors import Issue

# roles of a plain string, which decide how an unbound one is explained
VALUE = 0  # an expression value: a variable read
HEAD = 1  # element 0 of a call: an operator name
NAME = 2  # the names of @set/@def/import: the string is evaluated, then bound
KEY = 3  # a key of a dictionary expression
COMPONENT = 4  # the component of @run/@use
FLUENT = 5  # the variable of a points utility rule

_SCALARS = (int, bool, type(None))
READS_INPUT = frozenset({"_confidence", "_input", "_nlu"})  # symbols that read the visible input
_EFFECT_LIST = ", ".join(EFFECT_ORDER)
FLAG_KEYS = FLAGS | META
# effect -> every key a statement with that effect may have
_ALLOWED = {
    eff: FLAG_KEYS | {eff} | {m for m, owners in MODIFIERS.items() if eff in owners}
    for eff in EFFECT_ORDER
}


@dataclass
class RootFacts:
    """What one root (main or a component) does outside operator bodies."""

    pointer: str
    acts: list[str] = field(default_factory=list)
    awaits: list[str] = field(default_factory=list)
    # (literal component name or None when computed, statement pointer)
    runs: list[tuple[str | None, str]] = field(default_factory=list)
    # reacting to input, ending or spending onces: passes may stop making progress (§4.2)
    reads_input: bool = False
    pops: bool = False
    onces: bool = False


Use = tuple[str, str, "str | int", int]  # name, parent pointer, child token, role



class Walker:
    """Walks statements and expressions once, collecting issues and facts."""

    def __init__(self, components: set[str]) -> None:
        self.components = components
        self.errors: list[Issue] = []
        self.warnings: list[Issue] = []
        self.bound: set[str] = set()
        self.uses: list[Use] = []
        self.ids: dict[str, str] = {}
        self.used_components: dict[str, str] = {}
        # None is main; components by name
        self.roots: dict[str | None, RootFacts] = {}
        self.facts = RootFacts("")
        self.too_deep = False
        self.has_utility = False
        self.main_pointer: str | None = None
        self._effects = {
            "@act": self._act,
            "@set": self._set,
            "@def": self._def,
            "@run": self._run,
            "@use": self._use,
            "@pop": self._pop,
            "@hop": self._hop,
            "@do": self._do,
            "@fork": self._fork,
        }

    # ---- reporting -------------------------------------------------------------------

    def error(self, pointer: str, message: str, suggestion: str | None = None,
              code: str = "invalid") -> None:
        self.errors.append(Issue(pointer, message, suggestion, code, "error"))

    def warn(self, pointer: str, message: str, code: str, suggestion: str | None = None) -> None:
        self.warnings.append(Issue(pointer, message, suggestion, code, "warning"))

    def deep(self, pointer: str) -> None:
        if not self.too_deep:
            self.too_deep = True
            self.error(
                pointer,
                f"The program is nested too deeply here (more than {MAX_LEVEL} levels of "
                "statements and expressions). Split it into components or operators.",
                code="too_deep",
            )

    def not_json(self, value: Any, pointer: str) -> None:
        if isinstance(value, float):
            self.error(pointer, f"{value!r} is not a JSON number; use a finite number.",
                       code="not_json")
        else:
            self.error(pointer, f"This is {describe(value)}, which is not a JSON value. "
                       "Only objects, lists, strings, numbers, true, false and null are allowed.",
                       code="not_json")

    # ---- roots -----------------------------------------------------------------------

    def root(self, name: str | None, statement: Any, pointer: str, level: int) -> None:
        """Walk a root statement (``main`` or a component)."""
        self.facts = self.roots[name] = RootFacts(pointer)
        self.statement(statement, pointer, level, False)

    # ---- statements ------------------------------------------------------------------

    def statement(self, s: Any, ptr: str, level: int, in_def: bool) -> None:
        if type(s) is not dict:
            if not isinstance(s, dict):
                self._not_statement(s, ptr)
                return
            s = dict(s)  # a dict subclass (OrderedDict, say) is a JSON object too
        if level > MAX_LEVEL:
            self.deep(ptr)
            return
        found = EFFECTS.intersection(s)
        if len(found) == 1:
            (effect,) = found
            if not _ALLOWED[effect].issuperset(s) or (
                effect in REQUIRED_MODIFIER and REQUIRED_MODIFIER[effect] not in s
            ):
                self._bad_keys(s, [effect], effect, ptr)
            if len(s) > 1 and not FLAG_KEYS.isdisjoint(s):
                self._flags(s, ptr, level, in_def)
            self._effects[effect](s, ptr, level, in_def)
            return
        effects = [k for k in EFFECT_ORDER if k in found]
        self._bad_keys(s, effects, None, ptr)
        if not FLAG_KEYS.isdisjoint(s):
            self._flags(s, ptr, level, in_def)
        for eff in effects:
            self._effects[eff](s, ptr, level, in_def)

    def _bad_keys(self, s: dict[str, Any], effects: list[str], effect: str | None,
                  ptr: str) -> None:
        """The slow path: diagnose unknown keys, effect counts and modifiers."""
        suggested_effect = False
        if not STATEMENT_KEYS.issuperset(s):
            suggested_effect = self._unknown_keys(s, s.keys() - STATEMENT_KEYS, ptr)
        if effect is None:
            self._effect_count(effects, suggested_effect, ptr)
        self._modifiers(s, effects, effect, ptr)

    def _effect_count(self, effects: list[str], suggested_effect: bool, ptr: str) -> None:
        if not effects:
            if not suggested_effect:
                self.error(ptr, "This statement has no effect: it must have exactly one of "
                           f"{_EFFECT_LIST} (for example \"@act\": \"`Hello`\").",
                           code="no_effect")
        else:
            both = " and ".join(f'"{e}"' for e in effects)
            self.error(ptr, f"This statement has more than one effect ({both}); a statement "
                       "does exactly one thing. Split it into separate statements inside a "
                       '"@do" list.', code="many_effects")

    def _flags(self, s: dict[str, Any], ptr: str, level: int, in_def: bool) -> None:
        if "if" in s:
            cond = s["if"]
            self.value(cond, ptr, "if", level + 1)
            if _is_false_literal(cond):
                self.warn(f"{ptr}/if", "This statement can never run: its \"if\" is always "
                          "false. Remove the statement or change the condition.",
                          "unreachable_branch")
        if "await" in s:
            self.value(s["await"], ptr, "await", level + 1)
            if in_def:
                self._impure(f"{ptr}/await", '"await"')
            else:
                self.facts.awaits.append(f"{ptr}/await")
        if "once" in s:
            once = s["once"]
            if once is True:
                self.facts.onces = True
            elif type(once) is not bool:
                self.error(f"{ptr}/once", "\"once\" must be true or false, not "
                           f"{describe(once)}.", code="bad_type")
        if "id" in s:
            self._id(s["id"], ptr)
        if "note" in s and not isinstance(s["note"], str):
            self.error(f"{ptr}/note", "\"note\" is a comment and must be a string, not "
                       f"{describe(s['note'])}.", code="bad_type")

    def _not_statement(self, s: Any, ptr: str) -> None:
        example = '{"@act": "`Hello`"}'
        hint = None
        if isinstance(s, str) and is_literal(s):
            hint = '{"@act": "' + s + '"}'
        self.error(ptr, f"A statement is expected here (a JSON object such as {example}), "
                   f"but this is {describe(s)}.", hint, code="not_a_statement")

    def _unknown_keys(self, s: dict[Any, Any], unknown: set[Any], ptr: str) -> bool:
        """Report unknown keys; true when one is a near miss of an effect."""
        suggested_effect = False
        for key in s:
            if key not in unknown:
                continue
            if not isinstance(key, str):
                self.error(ptr, f"Object keys must be strings, not {describe(key)}.",
                           code="not_json")
                continue
            hint = near_miss(key, STATEMENT_KEYS)
            if hint is not None and hint in EFFECTS and not (EFFECTS & s.keys()):
                suggested_effect = True
            extra = ""
            if key in ("main", "fluents", "components", "utility", "intents", "nlu"):
                extra = ' That key belongs in a policy document (an object with "dmpl": "1.0").'
            self.error(ptr, f'Unknown key "{key}" in this statement.{did_you_mean(hint)}'
                       f"{extra}" + ("" if hint else " A statement may have: "
                                     f"{_EFFECT_LIST}, if, await, once, val, args, import, "
                                     "scheme, id, note."),
                       hint, code="unknown_key")
        return suggested_effect

    def _modifiers(self, s: dict[str, Any], effects: list[str], effect: str | None,
                   ptr: str) -> None:
        for mod, owners in MODIFIERS.items():
            if mod in s and not any(e in owners for e in effects):
                owner_text = " or ".join(f'"{o}"' for o in owners)
                have = f'its effect is "{effect}"' if effect else "it has no such effect"
                self.error(ptr, f'"{mod}" only goes with {owner_text}, but {have}. Remove '
                           f'"{mod}" or use {owner_text}.', code="stray_modifier")
        if effect is not None:
            need = REQUIRED_MODIFIER.get(effect)
            if need is not None and need not in s:
                what = "the value to set" if effect == "@set" else "the operator's body"
                self.error(ptr, f'"{effect}" needs a "{need}" key with {what}, for example '
                           + ('{"@set": "`count`", "val": 0}.' if effect == "@set" else
                              '{"@def": ["", "`double`", "`x`"], "val": {"@pop": ["*", 2, "x"]}}.'),
                           code="missing_modifier")

    def _id(self, ident: Any, ptr: str) -> None:
        if not isinstance(ident, str):
            self.error(f"{ptr}/id", f'"id" must be a string, not {describe(ident)}.',
                       code="bad_type")
            return
        first = self.ids.get(ident)
        if first is not None:
            self.error(f"{ptr}/id", f'The id "{ident}" is already used by the statement at '
                       f"{first or 'the top of the program'}. Every id must be unique in the document.",
                       code="duplicate_id")
        else:
            self.ids[ident] = ptr

    def _impure(self, pointer: str, what: str) -> None:
        self.warn(pointer, f"{what} is not allowed inside an operator body (@def): operators "
                  "must be pure so that planning can simulate them. Running it will stop the "
                  "program with a purity_error.", "impure_operator")

    # ---- effects ---------------------------------------------------------------------

    def _act(self, s: dict[str, Any], ptr: str, level: int, in_def: bool) -> None:
        self.value(s["@act"], ptr, "@act", level + 1)
        if in_def:
            self._impure(ptr, '"@act"')
        else:
            self.facts.acts.append(ptr)

    def _set(self, s: dict[str, Any], ptr: str, level: int, in_def: bool) -> None:
        self.target(s["@set"], ptr, "@set", level + 1, allow_dict=True)
        if "val" in s:
            self.value(s["val"], ptr, "val", level + 1)

    def _def(self, s: dict[str, Any], ptr: str, level: int, in_def: bool) -> None:
        self.target(s["@def"], ptr, "@def", level + 1, allow_dict=False)
        if "val" in s:
            self.statement(s["val"], f"{ptr}/val", level + 1, True)

    def _component(self, s: dict[str, Any], ptr: str, key: str, level: int) -> str | None:
        c = s[key]
        if type(c) is str and is_literal(c):
            name = c[1:-1]
            if name not in self.components:
                hint = near_miss(name, self.components, cutoff=0.6)
                where = ("This document defines no components" if not self.components else
                         "The document's components are " +
                         ", ".join(f'"{n}"' for n in sorted(self.components)[:10]))
                self.error(f"{ptr}/{key}", f'There is no component named "{name}". {where}.'
                           f"{did_you_mean(hint)}",
                           None if hint is None else f"`{hint}`", code="missing_component")
            return name
        self.value(c, ptr, key, level + 1, COMPONENT)
        return None

    def _run(self, s: dict[str, Any], ptr: str, level: int, in_def: bool) -> None:
        name = self._component(s, ptr, "@run", level)
        if "args" in s:
            self.value(s["args"], ptr, "args", level + 1)
        if in_def:
            self._impure(ptr, '"@run"')
        else:
            self.facts.runs.append((name, ptr))

    def _use(self, s: dict[str, Any], ptr: str, level: int, in_def: bool) -> None:
        name = self._component(s, ptr, "@use", level)
        if name is not None:
            self.used_components.setdefault(name, ptr)
        if "import" in s:
            self.target(s["import"], ptr, "import", level + 1, allow_dict=False)

    def _pop(self, s: dict[str, Any], ptr: str, level: int, in_def: bool) -> None:
        self.value(s["@pop"], ptr, "@pop", level + 1)
        if not in_def:
            self.facts.pops = True

    def _hop(self, s: dict[str, Any], ptr: str, level: int, in_def: bool) -> None:
        n = s["@hop"]
        if type(n) is int and n >= 1:
            return
        hint = None
        if isinstance(n, float) and n.is_integer() and n >= 1:
            hint = str(int(n))
            why = f"write {hint} without the decimal point"
        elif isinstance(n, bool):
            why = f"{describe(n)} is not a number"
        elif isinstance(n, int | float):
            why = f"{n!r} is too small" if n < 1 else f"{n!r} is not a whole number"
        else:
            why = f"this is {describe(n)}; it cannot be computed"
        self.error(f"{ptr}/@hop", "\"@hop\" must be a whole number of at least 1 (how many "
                   f"enclosing statements to go back up): {why}.", hint, code="bad_hop")

    def _branches(self, s: dict[str, Any], key: str, ptr: str, level: int,
                  in_def: bool) -> list[Any] | None:
        body = s[key]
        sub = f"{ptr}/{key}"
        if type(body) is not list:
            hint = "wrap it in [ ]" if isinstance(body, dict) else None
            self.error(sub, f'"{key}" takes a list of statements, but this is '
                       f"{describe(body)}." + (" Wrap the statement in [ ]." if hint else ""),
                       code="bad_type")
            return None
        statement = self.statement
        level += 1
        for i, child in enumerate(body):
            statement(child, f"{sub}/{i}", level, in_def)
        return body

    def _do(self, s: dict[str, Any], ptr: str, level: int, in_def: bool) -> None:
        self._branches(s, "@do", ptr, level, in_def)

    def _fork(self, s: dict[str, Any], ptr: str, level: int, in_def: bool) -> None:
        greedy = True
        if "scheme" in s:
            greedy = self._scheme(s["scheme"], ptr, level)
        body = self._branches(s, "@fork", ptr, level, in_def)
        if body is not None and greedy:
            self._unreachable(body, f"{ptr}/@fork")

    def _scheme(self, sch: Any, ptr: str, level: int) -> bool:
        """§10.1: the plain object, or an expression (checked now when it is constant)."""
        if not is_expression(sch) or (type(sch) is str and sch in SCHEME_KEYS):
            # A bare "greedy" is surely the plain object mistyped, not a variable of that name.
            return check_scheme(self, sch, f"{ptr}/scheme")
        value = constant_value(sch)
        if value is NOT_CONSTANT:
            self.value(sch, ptr, "scheme", level + 1)
            return False
        return check_scheme(self, value, f"{ptr}/scheme")

    def _unreachable(self, body: list[Any], sub: str) -> None:
        for i, branch in enumerate(body[:-1]):
            if type(branch) is dict and _always_eligible(branch):
                for j in range(i + 1, len(body)):
                    self.warn(f"{sub}/{j}", "This branch can never run: the branch before it "
                              f"({sub}/{i}) has no \"if\" and no \"once\", so this fork always "
                              "picks that one first. Give it a condition or move it last.",
                              "unreachable_branch")
                return

    # ---- expressions -----------------------------------------------------------------

    def target(self, names: Any, ptr: str, key: str, level: int, allow_dict: bool) -> None:
        """The names of @set, the signature of @def or the imports of @use: bind literals."""
        t = type(names)
        if t is str:
            if is_literal(names):
                self.bound.add(names[1:-1])
            elif names not in PREDEFINED:
                self.uses.append((names, ptr, key, NAME))
            return
        if t is list and names and names[0] == "":
            if level > MAX_LEVEL:
                self.deep(f"{ptr}/{key}")
                return
            sub = f"{ptr}/{key}"
            for i in range(1, len(names)):
                x = names[i]
                if type(x) is str:
                    if is_literal(x):
                        self.bound.add(x[1:-1])
                    elif x not in PREDEFINED:
                        self.uses.append((x, sub, i, NAME))
                else:
                    self.value(x, sub, i, level + 1)
            return
        if t is dict and allow_dict:
            for k in names:
                if type(k) is str and is_literal(k):
                    self.bound.add(k[1:-1])
        self.value(names, ptr, key, level)

    def value(self, e: Any, parent: str, key: str | int, level: int, role: int = VALUE) -> None:
        """Check an expression at ``parent/key``."""
        t = type(e)
        if t is str:
            if not (len(e) > 1 and e[0] == "`" and e[-1] == "`"):
                if e not in PREDEFINED:
                    self.uses.append((e, parent, key, role))
                elif e in READS_INPUT:
                    self.facts.reads_input = True
        elif t is list:
            self.call(e, f"{parent}/{key}", level)
        elif t is dict:
            self.mapping(e, f"{parent}/{key}", level)
        elif t in _SCALARS:
            pass
        elif t is float:
            if not math.isfinite(e):
                self.not_json(e, f"{parent}/{key}")
        elif isinstance(e, str | int | float):
            self.value(_plain(e), parent, key, level, role)
        elif isinstance(e, list):
            self.call(list(e), f"{parent}/{key}", level)
        elif isinstance(e, dict):
            self.mapping(dict(e), f"{parent}/{key}", level)
        else:
            self.not_json(e, f"{parent}/{key}")

    def call(self, e: list[Any], ptr: str, level: int) -> None:
        if level > MAX_LEVEL:
            self.deep(ptr)
            return
        if not e:
            self.error(ptr, "An empty list [] is not allowed: a list in an expression is an "
                       "operator call, and this one names no operator. Write [\"\"] for the "
                       "empty list.", '[""]', code="empty_call")
            return
        uses = self.uses
        head = e[0]
        if type(head) is str:
            name = head[1:-1] if len(head) > 1 and head[0] == "`" and head[-1] == "`" else head
            if name not in PREDEFINED:
                uses.append((name, ptr, 0, HEAD))
            elif name == "input":
                self.facts.reads_input = True
        else:
            self.value(head, ptr, 0, level + 1)
        for i in range(1, len(e)):
            x = e[i]
            tx = type(x)
            if tx is str:
                if x[-1:] != "`" or x[:1] != "`" or len(x) < 2:
                    if x not in PREDEFINED:
                        uses.append((x, ptr, i, VALUE))
                    elif x in READS_INPUT:
                        self.facts.reads_input = True
            elif tx is list:
                self.call(x, f"{ptr}/{i}", level + 1)
            elif tx is int or tx is bool or x is None:
                pass
            else:
                self.value(x, ptr, i, level + 1)

    def mapping(self, d: dict[Any, Any], ptr: str, level: int) -> None:
        if level > MAX_LEVEL:
            self.deep(ptr)
            return
        if not d.keys().isdisjoint(EFFECTS):
            self.warn(ptr, "This looks like a statement, but a value is expected here, so it "
                      "will be read as a dictionary. Put statements in \"@do\" or \"@fork\" "
                      "lists.", "statement_as_value")
        for k, v in d.items():
            if type(k) is not str:
                self.error(ptr, f"Object keys must be strings, not {describe(k)}.",
                           code="not_json")
                continue
            tok = esc(k)
            if not (len(k) > 1 and k[0] == "`" and k[-1] == "`") and k not in PREDEFINED:
                self.uses.append((k, ptr, tok, KEY))
            self.value(v, ptr, tok, level + 1)

    def data(self, e: Any, ptr: str, level: int) -> None:
        """Plain JSON data (fluent values, situations): only JSON-ness and depth."""
        t = type(e)
        if t is str or t in _SCALARS:
            return
        if t is float:
            if not math.isfinite(e):
                self.not_json(e, ptr)
            return
        if level > MAX_LEVEL:
            self.deep(ptr)
            return
        if t is list:
            for i, x in enumerate(e):
                if type(x) is not str:
                    self.data(x, f"{ptr}/{i}", level + 1)
        elif t is dict:
            for k, v in e.items():
                if type(k) is not str:
                    self.error(ptr, f"Object keys must be strings, not {describe(k)}.",
                               code="not_json")
                elif type(v) is not str:
                    self.data(v, f"{ptr}/{esc(k)}", level + 1)
        elif not isinstance(e, str | int | float):
            self.not_json(e, ptr)


def _plain(e: str | int | float) -> str | int | float:
    """The plain builtin value of a subclass instance (an str enum, say)."""
    for base in (bool, str, int, float):
        if isinstance(e, base):
            return base(e)
    return e


def _is_false_literal(cond: Any) -> bool:
    if type(cond) is bool:
        return cond is False
    if cond is None or (type(cond) is dict and not cond):
        return True
    if type(cond) in (int, float):
        return bool(cond == 0)
    if type(cond) is str:
        return cond == "``"
    return type(cond) is list and cond == [""]


def _always_eligible(branch: dict[str, Any]) -> bool:
    if branch.get("once") is True:
        return False
    if "if" not in branch:
        return True
    cond = branch["if"]
    return cond is True


__all__ = ["COMPONENT", "FLUENT", "HEAD", "KEY", "NAME", "VALUE",
           "RootFacts", "Use", "Walker"]
