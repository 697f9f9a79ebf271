"""From parsed blocks to a policy document (semantics §1.1), with the name checks."""

from __future__ import annotations

from typing import Any

from dmpl_core.errors import TextSyntaxError
from dmpl_core.textsyntax._lexer import Token, tokenize
from dmpl_core.textsyntax._names import BUILTIN_OPERATORS, READ_ONLY
from dmpl_core.textsyntax._parser import FunctionDef, Parsed, Parser


def parse_text(text: str, source: str = "<text>") -> Parsed:
    """Parse without assembling; raises :class:`TextSyntaxError`."""
    if not isinstance(text, str):
        raise TextSyntaxError(f"expected text, got {type(text).__name__}", 1, 1, "", source)
    try:
        return Parser(tokenize(text, source), source).program()
    except RecursionError:  # the nesting limit should prevent this; never crash regardless
        raise TextSyntaxError("text nested too deeply", 1, 1, "", source) from None


def compile_parsed(parsed: Parsed, source: str) -> dict[str, Any]:
    """Check names across blocks and build the document."""
    _check(parsed, source)
    doc: dict[str, Any] = {"dmpl": "1.0", **parsed.meta}
    if parsed.fluents is not None:
        doc["fluents"] = parsed.fluents
    if parsed.intents:
        doc["intents"] = parsed.intents
    if parsed.utility:
        doc["utility"] = parsed.utility
    fork: dict[str, Any] = {"@fork": parsed.actions}
    if parsed.scheme is not None:
        fork = {"scheme": parsed.scheme, **fork}
    if not parsed.functions:
        doc["main"] = fork
        return doc
    doc["components"] = {f.token.value: function_component(f) for f in parsed.functions}
    uses = [use_statement(str(f.token.value)) for f in parsed.functions]
    doc["main"] = {"@do": [*uses, fork]}
    return doc


def function_component(f: FunctionDef) -> dict[str, Any]:
    """A component whose one pass (``@use``) binds the function ``f`` (§3.3 ``@def``)."""
    body = f.body[0] if len(f.body) == 1 else {"@do": f.body}
    return {"@def": ["", f"`{f.token.value}`", *(f"`{p.value}`" for p in f.params)],
            "val": body}


def use_statement(name: str) -> dict[str, Any]:
    """Import function ``name`` from its component, every pass (re-binding is no progress)."""
    return {"@use": f"`{name}`", "import": ["", f"`{name}`"]}


def _fail(message: str, tok: Token, source: str) -> TextSyntaxError:
    return TextSyntaxError(message, tok.line, tok.column, tok.text[:40], source)


def _check(parsed: Parsed, source: str) -> None:
    functions: dict[str, FunctionDef] = {}
    fluents = set(parsed.fluents or {})
    for f in parsed.functions:
        name = str(f.token.value)
        if name in BUILTIN_OPERATORS or name in READ_ONLY:
            raise _fail(f"{name!r} is a built-in and cannot be redefined", f.token, source)
        if name in functions:
            raise _fail(f"Function {name!r} is already defined at line "
                        f"{functions[name].token.line}", f.token, source)
        if name in fluents:
            raise _fail(f"{name!r} is both a fluent and a Function", f.token, source)
        seen: set[str] = set()
        for p in f.params:
            if p.value in seen:
                raise _fail(f"parameter {p.text!r} appears twice", p, source)
            seen.add(str(p.value))
        functions[name] = f
    for tok in parsed.assigned:
        if tok.value in READ_ONLY:
            raise _fail(f"{tok.text!r} is read-only (set by the runtime)", tok, source)
        if tok.value in functions:
            raise _fail(f"{tok.text!r} is a Function; choose another variable name", tok, source)
    _check_calls(parsed, functions, source)
    known = ({str(t.value) for t in parsed.assigned} | set(functions) | BUILTIN_OPERATORS
             | READ_ONLY | {str(p.value) for f in parsed.functions for p in f.params})
    for tok in parsed.symbols:
        _check_symbol(tok, known, source)


def _check_calls(parsed: Parsed, functions: dict[str, FunctionDef], source: str) -> None:
    inside = {id(c): f for f in parsed.functions for c in f.calls}
    for call in parsed.calls:
        tok, count = call
        callee = functions.get(str(tok.value))
        if callee is None:
            continue
        if count != len(callee.params):
            raise _fail(f"{tok.text!r} takes {len(callee.params)} argument(s), "
                        f"{count} given", tok, source)
        caller = inside.get(id(call))
        if caller is not None and caller is not callee:
            raise _fail(f"Function {caller.token.text!r} cannot call Function {tok.text!r}: "
                        "each Function is its own component, imported separately", tok, source)


def _check_symbol(tok: Token, known: set[str], source: str) -> None:
    name = str(tok.value)
    if name == "input":
        raise _fail("'input' alone is the operator itself (always true): write input() "
                    "for 'an input is visible' or input(\"yes\") to test it", tok, source)
    if "-" in name and name not in known and any(p in known for p in name.split("-")):
        spaced = " - ".join(name.split("-"))
        raise _fail(f"{name!r} is read as one name (hyphens join words, as in cake-type) and "
                    f"nothing sets it; to subtract write {spaced!r}", tok, source)
