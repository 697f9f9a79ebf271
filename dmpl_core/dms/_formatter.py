"""DMPL to DMS, where the document fits: what DMS cannot say is a ``DoesNotFit`` naming the
JSON Pointer and the reason. The output compiles back to a document that behaves the same, and
formatting that document again gives the same text (the round trip is stable)."""

from __future__ import annotations

import json
import math
from typing import Any

from dmpl_core.dms._lexer import NAME_RE
from dmpl_core.dms._parser import STATEMENT_WORDS, VALUE_WORDS, rename
from dmpl_core.errors import DmplError

_INDENT = "  "
# Binding strength of each binary operator (higher binds tighter), as the parser reads them.
_STRENGTH = {"&&": 1, "||": 2, "==": 3, "in": 4, "<=": 5, ">=": 5, "<": 5, ">": 5, "!=": 5,
             "++": 6, "+": 6, "-": 6, "%": 6, "*": 7, "/": 7}
_UNARY = 8
_ATOM = 9
_RESERVED = STATEMENT_WORDS | frozenset(VALUE_WORDS) | {"is", "in", "import", "_"}
_KEY_RE = NAME_RE


class DoesNotFit(DmplError):
    """This document has something DMS cannot write (``pointer``: where)."""

    def __init__(self, pointer: str, reason: str) -> None:
        self.pointer = pointer
        self.reason = reason
        super().__init__(f"{pointer or '/'}: {reason}")


def format_dms(doc: Any) -> str:
    """The document (or bare statement) as DMS text; raises ``DoesNotFit``."""
    if isinstance(doc, dict) and "dmpl" in doc:
        extra = sorted(k for k in doc if k not in ("dmpl", "main", "components"))
        if extra:
            raise DoesNotFit("/" + extra[0], f'DMS has no place for the document\'s "{extra[0]}"')
        main, root = doc.get("main"), "/main"
        components = doc.get("components") or {}
    else:
        main, root, components = doc, "", {}
    f = _Formatter(_names(doc))
    lines = f.body(main, root, 0)
    if not isinstance(components, dict):
        raise DoesNotFit("/components", "components must be an object")
    for name, comp in components.items():
        if not isinstance(name, str) or '"' in name or "\\" in name:
            raise DoesNotFit("/components", f"the component name {name!r} cannot be written")
        lines += ["", f'component "{name}" {{', *f.body(comp, f"/components/{_esc(name)}", 1),
                  "}"]
    return "\n".join(lines).strip("\n") + "\n"


def _esc(token: str) -> str:
    return token.replace("~", "~0").replace("/", "~1")


class _Formatter:
    def __init__(self, used: set[str]) -> None:
        self.used = used  # every name in the document: a variable introduced must be new

    def body(self, s: Any, ptr: str, level: int) -> list[str]:
        """``s`` as the statements of a block: a plain ``@do`` opens up, anything else is one."""
        if isinstance(s, dict) and set(s) == {"@do"} and isinstance(s["@do"], list):
            out: list[str] = []
            for i, child in enumerate(s["@do"]):
                out += self.statement(child, f"{ptr}/@do/{i}", level)
            return out
        return self.statement(s, ptr, level)

    def statement(self, s: Any, ptr: str, level: int) -> list[str]:
        pad = _INDENT * level
        if not isinstance(s, dict):
            raise DoesNotFit(ptr, "not a statement")
        if "id" in s:
            raise DoesNotFit(f"{ptr}", 'DMS has no place for a statement\'s "id"')
        rest = dict(s)
        if "note" in rest:
            return _comment(rest.pop("note"), ptr, pad) + self.statement(rest, ptr, level)
        if "if" in rest:
            cond = self.expr(rest.pop("if"), f"{ptr}/if")
            return [f"{pad}if {cond} {{", *self.body(rest, ptr, level + 1), f"{pad}}}"]
        if rest.get("once") is True:
            del rest["once"]
            return [f"{pad}once {{", *self.body(rest, ptr, level + 1), f"{pad}}}"]
        if "once" in rest:
            if rest["once"] is not False:
                raise DoesNotFit(f"{ptr}/once", '"once" is true or false')
            del rest["once"]
        if "await" in rest:
            cond_src = rest.pop("await")
            if cond_src == ["input"] and "@fork" in rest and set(rest) == {"@fork"}:
                return self.input_fork(rest["@fork"], ptr, level)
            cond = self.expr(cond_src, f"{ptr}/await")
            return [f"{pad}await {cond} {{", *self.body(rest, ptr, level + 1), f"{pad}}}"]
        return self.effect(rest, ptr, level)

    def effect(self, s: dict[str, Any], ptr: str, level: int) -> list[str]:
        pad = _INDENT * level
        if "@do" in s and set(s) == {"@do"}:
            children = s["@do"]
            if (isinstance(children, list) and len(children) in (1, 2)
                    and isinstance(children[0], dict) and "@run" in children[0]):
                run = self.run(children, ptr, level)
                if run is not None:
                    return run
            # A block in a block: DMS has no bare braces, so "if true" keeps the grouping.
            return [f"{pad}if true {{", *self.body(s, ptr, level + 1), f"{pad}}}"]
        for key, word in (("@act", "act"), ("@pop", "pop")):
            if key in s and set(s) == {key}:
                return [f"{pad}{word} {self.expr(s[key], f'{ptr}/{key}')}"]
        if "@hop" in s and set(s) == {"@hop"}:
            if type(s["@hop"]) is not int:
                raise DoesNotFit(f"{ptr}/@hop", "@hop is a whole number")
            return [f"{pad}hop {s['@hop']}"]
        if "@set" in s and set(s) == {"@set", "val"}:
            return [f"{pad}{self.targets(s['@set'], f'{ptr}/@set')} = "
                    f"{self.expr(s['val'], f'{ptr}/val')}"]
        if "@def" in s and set(s) == {"@def", "val"}:
            return self.define(s, ptr, level)
        if "@use" in s and set(s) <= {"@use", "import"}:
            return [pad + self.use(s, ptr)]
        if "@run" in s and set(s) <= {"@run", "args"}:
            run = self.run([s], ptr, level, nested=False)
            if run is not None:
                return run
        if "@fork" in s and set(s) <= {"@fork", "scheme"}:
            return self.fork(s, ptr, level)
        raise DoesNotFit(ptr, "this statement has no DMS form (" +
                         ", ".join(sorted(k for k in s)) + ")")

    # -- statements with blocks ----------------------------------------------------------

    def branches(self, branches: Any, ptr: str, level: int) -> list[str]:
        if not isinstance(branches, list):
            raise DoesNotFit(ptr, "the branches must be a list")
        pad = _INDENT * level
        out: list[str] = []
        for i, b in enumerate(branches):
            bp = f"{ptr}/{i}"
            if not isinstance(b, dict):
                raise DoesNotFit(bp, "not a statement")
            if "once" in b and b["once"] is not False:
                raise DoesNotFit(f"{bp}/once", "DMS has no once branch (a spent branch is "
                                 "skipped; a once block inside a branch is not)")
            if "id" in b:
                raise DoesNotFit(bp, 'DMS has no place for a statement\'s "id"')
            rest = {k: v for k, v in b.items() if k not in ("if", "once", "note")}
            cond = "_" if "if" not in b else self.expr(b["if"], f"{bp}/if")
            if "note" in b:
                out += _comment(b["note"], bp, pad)
            out += [f"{pad}{cond} {{", *self.body(rest, bp, level + 1), f"{pad}}}"]
        return out

    def fork(self, s: dict[str, Any], ptr: str, level: int) -> list[str]:
        pad = _INDENT * level
        head = ""
        if "scheme" in s:
            head = self.scheme(s["scheme"], f"{ptr}/scheme") + "\n" + pad
        branches = s["@fork"]
        if not head and _if_chain(branches):
            try:
                return self.if_chain(branches, f"{ptr}/@fork", level)
            except _NoChain:
                pass
        body = self.branches(branches, f"{ptr}/@fork", level + 1)
        return [f"{pad}{head}fork {{", *body, f"{pad}}}"]

    def if_chain(self, branches: list[Any], ptr: str, level: int) -> list[str]:
        """A greedy fork whose branches test conditions in turn: if / else if / else."""
        pad = _INDENT * level
        out: list[str] = []
        for i, b in enumerate(branches):
            rest = {k: v for k, v in b.items() if k != "if"}
            if "note" in b or "id" in b:  # an else-if line has no place for a comment
                raise _NoChain
            if "if" in b:
                cond = self.expr(b["if"], f"{ptr}/{i}/if")
                out.append(f"{pad}{'} else ' if i else ''}if {cond} {{")
            else:
                out.append(f"{pad}}} else {{")
            out += self.body(rest, f"{ptr}/{i}", level + 1)
        return [*out, f"{pad}}}"]

    def scheme(self, sch: Any, ptr: str) -> str:
        from dmpl_core._scheme import is_expression

        if is_expression(sch):
            if not isinstance(sch, dict):
                raise DoesNotFit(ptr, "DMS writes a strategy as #{…}, not a computed value")
            return "#" + self.expr(sch, ptr)
        if not isinstance(sch, dict):
            raise DoesNotFit(ptr, "a scheme is an object")
        plain = dict(sch)
        # #{…} is an expression, whose idle default is false (§10.1): keep the plain default.
        if ("depth" in plain or "mcts" in plain) and "idle" not in plain and plain.get("depth") != 0:
            plain["idle"] = True
        return "#" + self.expr({f"`{k}`": _as_expr(v) for k, v in plain.items()}, ptr)

    def input_fork(self, branches: Any, ptr: str, level: int) -> list[str]:
        pad = _INDENT * level
        var = _fresh("response", self.used)
        body = self.branches(rename(branches, "_nlu", var), f"{ptr}/@fork", level + 1)
        return [f"{pad}input -> {var} {{", *body, f"{pad}}}"]

    def run(self, parts: list[Any], ptr: str, level: int, nested: bool = True) -> list[str] | None:
        pad = _INDENT * level
        run = parts[0]
        rp = f"{ptr}/@do/0" if nested else ptr
        if set(run) - {"@run", "args"}:
            return None
        target = self.expr(run["@run"], f"{rp}/@run")
        args = run.get("args")
        if len(parts) == 1:
            if args is None:
                return [f"{pad}run {target}"] if nested else None
            return [f"{pad}run {target} {self.arguments(args, f'{rp}/args')}"] if nested else None
        fork = parts[1]
        if not (isinstance(fork, dict) and set(fork) == {"@fork", "await"}
                and fork["await"] == ["return"]):
            return None
        var = _fresh("result", self.used)
        arglist = self.arguments(args if args is not None else [""], f"{rp}/args")
        body = self.branches(rename(fork["@fork"], "_return", var), f"{ptr}/@do/1/@fork",
                             level + 1)
        return [f"{pad}run {target} {arglist} -> {var} {{", *body, f"{pad}}}"]

    def arguments(self, args: Any, ptr: str) -> str:
        if not (isinstance(args, list) and args and args[0] == ""):
            raise DoesNotFit(ptr, "DMS passes a run's arguments as a list written out, (a, b)")
        return "(" + ", ".join(self.expr(a, f"{ptr}/{i}") for i, a in enumerate(args[1:], 1)) + ")"

    def define(self, s: dict[str, Any], ptr: str, level: int) -> list[str]:
        pad = _INDENT * level
        sig = s["@def"]
        if not (isinstance(sig, list) and len(sig) >= 2 and sig[0] == ""
                and all(_literal_name(x) for x in sig[1:])):
            raise DoesNotFit(f"{ptr}/@def", "DMS writes a function as def name(params)")
        name, *params = (x[1:-1] for x in sig[1:])
        return [f"{pad}def {name}({', '.join(params)}) {{", *self.body(s["val"], f"{ptr}/val",
                                                                      level + 1), f"{pad}}}"]

    def use(self, s: dict[str, Any], ptr: str) -> str:
        target = s["@use"]
        if not (isinstance(target, str) and len(target) > 1 and target[0] == target[-1] == "`"
                and '"' not in target[1:-1] and "\\" not in target[1:-1]):
            raise DoesNotFit(f"{ptr}/@use", "DMS names a used component in quotes")
        names = s.get("import")
        if names is None:
            return f'use "{target[1:-1]}" import _'
        if isinstance(names, str):
            names = ["", names]
        if not (isinstance(names, list) and len(names) > 1 and names[0] == ""
                and all(_literal_name(x) or x == "`_`" for x in names[1:])):
            raise DoesNotFit(f"{ptr}/import", "DMS imports a list of names")
        return f'use "{target[1:-1]}" import ' + ", ".join(x[1:-1] for x in names[1:])

    def targets(self, names: Any, ptr: str) -> str:
        if _literal_name(names):
            return str(names[1:-1])
        if (isinstance(names, list) and len(names) > 1 and names[0] == ""
                and all(_literal_name(x) for x in names[1:])):
            return ", ".join(x[1:-1] for x in names[1:])
        raise DoesNotFit(ptr, "DMS sets a name or a list of names")

    # -- expressions ---------------------------------------------------------------------

    def expr(self, e: Any, ptr: str) -> str:
        return self._expr(e, ptr)[0]

    def _expr(self, e: Any, ptr: str) -> tuple[str, int]:
        t = type(e)
        if e is None:
            return "null", _ATOM
        if t is bool:
            return ("true" if e else "false"), _ATOM
        if t is int:
            return (str(e), _ATOM) if e >= 0 else (str(e), _UNARY)
        if t is float:
            if not math.isfinite(e):
                raise DoesNotFit(ptr, "not a finite number")
            if e.is_integer():
                # DMS reads 2.0 as the integer 2 (as the W3C compiler does); "/" keeps it a float.
                return f"{int(e)} / 1", _STRENGTH["/"]
            return repr(e), (_ATOM if e >= 0 else _UNARY)
        if t is str:
            if len(e) > 1 and e[0] == "`" and e[-1] == "`":
                return json.dumps(e[1:-1], ensure_ascii=False), _ATOM
            return self.symbol(e, ptr), _ATOM
        if t is dict:
            return self.dictionary(e, ptr), _ATOM
        if t is list:
            return self.call(e, ptr)
        raise DoesNotFit(ptr, f"{e!r} is not a JSON value")

    def symbol(self, name: str, ptr: str) -> str:
        if not NAME_RE.fullmatch(name) or name in _RESERVED:
            raise DoesNotFit(ptr, f"the name {name!r} cannot be written in DMS")
        return name

    def dictionary(self, d: dict[str, Any], ptr: str) -> str:
        parts = []
        for k, v in d.items():
            if not (isinstance(k, str) and len(k) > 1 and k[0] == k[-1] == "`"):
                raise DoesNotFit(ptr, f"the key {k!r} is computed; DMS keys are written out")
            key = k[1:-1]
            shown = key if _KEY_RE.fullmatch(key) else json.dumps(key, ensure_ascii=False)
            parts.append(f"{shown}: {self.expr(v, f'{ptr}/{_esc(k)}')}")
        return "{" + ", ".join(parts) + "}"

    def call(self, e: list[Any], ptr: str) -> tuple[str, int]:
        if not e:
            raise DoesNotFit(ptr, "an empty call")
        head, args = e[0], e[1:]
        name = head[1:-1] if isinstance(head, str) and len(head) > 1 and head[0] == head[-1] == "`" else head
        sub = [self._expr(a, f"{ptr}/{i}") for i, a in enumerate(args, 1)]
        if name == "":
            return "[" + ", ".join(s for s, _ in sub) + "]", _ATOM
        if (isinstance(name, str) and name in _STRENGTH and len(args) >= 2 and name != "in") or (
                name == "in" and len(args) == 2):
            strength = _STRENGTH[name]
            # "a || b && c" reads as (a || b) && c in DMS: mixed logic always gets parentheses.
            first = 3 if strength <= 2 and sub[0][1] <= 2 and sub[0][1] != strength else strength
            text = _wrap(sub[0], first)
            for s in sub[1:]:
                # left-associative: a right operand of the same strength needs parentheses
                text += f" {name} " + _wrap(s, strength + 1)
            return text, strength
        if name == "!" and len(args) == 1:
            return "!" + _wrap(sub[0], _UNARY), _UNARY
        if name == "-" and len(args) == 1:
            inner = _wrap(sub[0], _ATOM)
            return "-" + (f"({inner})" if inner.startswith("-") else inner), _UNARY
        if name == "?" and len(args) == 1:
            return f"exists({sub[0][0]})", _ATOM
        if name == "get" and len(args) == 2 and sub[1][1] == _ATOM and not isinstance(args[1], dict):
            return f"{sub[1][0]}[{sub[0][0]}]", _ATOM
        if name == "input":  # the operator; a keyword only before "->"
            callee = "input"
        elif isinstance(name, str):
            callee = self.symbol(name, f"{ptr}/0")
        else:
            callee = _wrap(self._expr(name, f"{ptr}/0"), _ATOM)
        return f"{callee}(" + ", ".join(s for s, _ in sub) + ")", _ATOM


class _NoChain(Exception):
    """A fork that looked like if / else if / else but has a branch note: written as fork."""


def _comment(note: Any, ptr: str, pad: str) -> list[str]:
    if not isinstance(note, str):
        raise DoesNotFit(f"{ptr}/note", "a note is text")
    return [f"{pad}//" + (f" {line}" if line else "") for line in note.split("\n")]


def _if_chain(branches: Any) -> bool:
    if not isinstance(branches, list) or not branches:
        return False
    if not all(isinstance(b, dict) and "once" not in b for b in branches):
        return False
    heads = branches if len(branches) == 1 else branches[:-1]
    return all("if" in b for b in heads)


def _wrap(part: tuple[str, int], need: int) -> str:
    text, strength = part
    return text if strength >= need else f"({text})"


def _as_expr(v: Any) -> Any:
    """A plain scheme value (taken as written) as an expression with the same value."""
    if isinstance(v, dict):
        return {f"`{k}`": _as_expr(x) for k, x in v.items()}
    if isinstance(v, list):
        return ["", *(_as_expr(x) for x in v)]
    if isinstance(v, str):
        return f"`{v}`"
    return v


def _literal_name(x: Any) -> bool:
    return (isinstance(x, str) and len(x) > 2 and x[0] == x[-1] == "`"
            and bool(NAME_RE.fullmatch(x[1:-1])) and x[1:-1] not in _RESERVED)


def _fresh(base: str, used: set[str]) -> str:
    """A variable name the document does not use (for input -> name and run … -> name)."""
    name, k = base, 2
    while name in used:
        name, k = f"{base}{k}", k + 1
    return name


def _names(tree: Any) -> set[str]:
    used: set[str] = set()
    todo = [tree]
    while todo:
        n = todo.pop()
        if isinstance(n, str):
            used.add(n.strip("`"))
        elif isinstance(n, list):
            todo.extend(n)
        elif isinstance(n, dict):
            todo.extend(n.values())
            todo.extend(n.keys())
    return used
