"""Policy documents written back as text syntax; the exact inverse of the compiler."""

from __future__ import annotations

from typing import Any

from dmpl_core.errors import Issue, TextSyntaxError, ValidationError
from dmpl_core.textsyntax._expression_format import (
    Unfit,
    expression,
    is_literal_string,
    literal,
    string,
)
from dmpl_core.textsyntax._names import READ_ONLY, is_plain_name
from dmpl_core.textsyntax._statements import mergeable, same_json, sensed_name

INDENT = "  "
_DOC_KEYS = ("dmpl", "name", "description", "fluents", "intents", "utility", "components",
             "main")


def format_document(doc: Any) -> str:
    """Text whose compilation is exactly ``doc``, or ``ValidationError`` naming the unfit part.

    The issue's ``code`` is ``not_text_syntax`` and its pointer the part with no text form.
    """
    try:
        text = _document(doc)
    except Unfit as exc:
        raise _error(exc.pointer, exc.message) from None
    except RecursionError:
        raise _error("", "the document is nested too deeply for the text syntax") from None
    from dmpl_core.textsyntax import compile_text  # the package imports this module

    try:
        back = compile_text(text, "<formatted>")
    except TextSyntaxError as exc:
        raise _error("", f"the document has no text form: {exc.message}") from None
    if not same_json(back, doc):
        where = _first_difference(doc, back, "")
        raise _error(where, "this part has no text form of its own (its text reads back as a "
                     "different document)")
    return text


def _error(pointer: str, message: str) -> ValidationError:
    return ValidationError([Issue(pointer, message, code="not_text_syntax")])


def _first_difference(a: Any, b: Any, pointer: str) -> str:
    if isinstance(a, dict) and isinstance(b, dict) and a.keys() == b.keys():
        for k in a:
            if not same_json(a[k], b[k]):
                return _first_difference(a[k], b[k], f"{pointer}/{k}")
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            if not same_json(x, y):
                return _first_difference(x, y, f"{pointer}/{i}")
    return pointer


def _only(obj: dict[str, Any], allowed: tuple[str, ...], pointer: str, what: str) -> None:
    for key in obj:
        if key not in allowed:
            raise Unfit(pointer, f"{what} has {key!r}, which the text syntax cannot express")


def _document(doc: Any) -> str:
    if not isinstance(doc, dict) or doc.get("dmpl") != "1.0" or "main" not in doc:
        raise Unfit("", 'the text syntax writes policy documents ({"dmpl": "1.0", "main": …})')
    if "nlu" in doc:
        raise Unfit("/nlu", "the NLU settings (the classifier's threshold) have no text form: "
                    'remove "nlu" to format the document, and set it again in the JSON')
    _only(doc, _DOC_KEYS, "", "the document")
    functions, fork, fork_ptr = _split_main(doc)
    blocks = [_plan(fork, fork_ptr)]
    meta = [f"{key.capitalize()} {string(_text(doc[key], key))}"
            for key in ("name", "description") if key in doc]
    if meta:
        blocks.insert(0, "\n".join(meta))
    if "fluents" in doc:
        blocks.append(_initialize(doc["fluents"]))
    intents = doc.get("intents", {})
    if not isinstance(intents, dict) or ("intents" in doc and not intents):
        raise Unfit("/intents", "intents is a non-empty object of label: [examples]")
    blocks.extend(_intent(label, examples, f"/intents/{label}")
                  for label, examples in intents.items())
    utility = doc.get("utility", [])
    if not isinstance(utility, list) or ("utility" in doc and not utility):
        raise Unfit("/utility", "utility is a non-empty list of rules in the text syntax")
    blocks.extend(_utility(rule, f"/utility/{i}") for i, rule in enumerate(utility))
    blocks.extend(_function(name, doc["components"][name], f"/components/{name}")
                  for name in functions)
    branches = fork["@fork"]
    blocks.extend(_action(b, f"{fork_ptr}/@fork/{i}") for i, b in enumerate(branches))
    return "\n\n".join(blocks) + "\n"


def _split_main(doc: dict[str, Any]) -> tuple[list[str], dict[str, Any], str]:
    main = doc["main"]
    components = doc.get("components")
    if not (isinstance(main, dict) and "@do" in main):
        if components is not None:
            raise Unfit("/components", "components are Functions, imported first by main")
        return [], _root_fork(main, "/main"), "/main"
    _only(main, ("@do",), "/main", "main")
    steps = main["@do"]
    if not isinstance(steps, list) or not steps or not isinstance(components, dict):
        raise Unfit("/main", "main is the Actions' fork, after the Functions' imports")
    names: list[str] = []
    for i, use in enumerate(steps[:-1]):
        name = _used_function(use, components)
        if name is None:
            raise Unfit(f"/main/@do/{i}", "only imports of Functions may come before the "
                        "Actions' fork")
        names.append(name)
    if sorted(names) != sorted(components):
        raise Unfit("/components", "every component must be a Function imported by main")
    last = f"/main/@do/{len(steps) - 1}"
    return names, _root_fork(steps[-1], last), last


def _used_function(use: Any, components: dict[str, Any]) -> str | None:
    if not (isinstance(use, dict) and set(use) == {"@use", "import"}):
        return None
    target = use["@use"]
    if not is_literal_string(target) or target[1:-1] not in components:
        return None
    name = target[1:-1]
    return name if same_json(use["import"], ["", target]) else None


def _root_fork(fork: Any, pointer: str) -> dict[str, Any]:
    if not (isinstance(fork, dict) and isinstance(fork.get("@fork"), list)):
        raise Unfit(pointer, "the Actions are the branches of one root @fork")
    _only(fork, ("scheme", "@fork"), pointer, "the Actions' fork")
    return fork


def _plan(fork: dict[str, Any], pointer: str) -> str:
    if "scheme" not in fork:
        return "Plan greedy"
    scheme = fork["scheme"]
    ptr = f"{pointer}/scheme"

    def whole(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool) and v >= 1

    if isinstance(scheme, dict) and set(scheme) == {"depth"} and whole(scheme["depth"]):
        return f"Plan depth {scheme['depth']}"
    if scheme == {"random": True} and scheme["random"] is True:
        return "Plan random"
    mcts = scheme.get("mcts") if isinstance(scheme, dict) and set(scheme) == {"mcts"} else None
    if isinstance(mcts, dict) and set(mcts) == {"iterations", "depth"} \
            and whole(mcts["iterations"]) and whole(mcts["depth"]):
        return f"Plan mcts iterations {mcts['iterations']} depth {mcts['depth']}"
    raise Unfit(ptr, "the scheme has no Plan line (Plan depth N | greedy | random | "
                "mcts iterations K depth D)")


def _text(value: Any, key: str) -> str:
    if not isinstance(value, str):
        raise Unfit(f"/{key}", f"{key} is a string")
    return value


def _name(value: Any, pointer: str, what: str) -> str:
    if not isinstance(value, str) or not is_plain_name(value) or value in READ_ONLY:
        raise Unfit(pointer, f"{what} {value!r} cannot be written as a name")
    return value


def _initialize(fluents: Any) -> str:
    if not isinstance(fluents, dict):
        raise Unfit("/fluents", "fluents is an object of name: value")
    lines = ["Initialize"]
    for key, value in fluents.items():
        ptr = f"/fluents/{key}"
        lines.append(f"{INDENT}{_name(key, ptr, 'the fluent')} <- {literal(value, ptr)}")
    return "\n".join([*lines, "end Initialize"])


def _intent(label: str, examples: Any, pointer: str) -> str:
    name = _name(label, pointer, "the intent label")
    if not (isinstance(examples, list) and all(isinstance(e, str) for e in examples)):
        raise Unfit(pointer, "an intent's examples are a list of strings")
    return "\n".join([f"Intent {name}", *(INDENT + string(e) for e in examples), "end Intent"])


def _utility(rule: Any, pointer: str) -> str:
    if isinstance(rule, dict) and set(rule) == {"fluent", "points"}:
        name = _name(rule["fluent"], f"{pointer}/fluent", "the fluent")
        points = rule["points"]
        if not isinstance(points, list):
            raise Unfit(f"{pointer}/points", "points are a list of [value, utility] pairs")
        return (f"Utility fluent {name}\n{INDENT}points {literal(points, f'{pointer}/points')}"
                "\nend Utility")
    if not (isinstance(rule, dict) and "reward" in rule):
        raise Unfit(pointer, "a utility rule is {if, reward} or {fluent, points}")
    _only(rule, ("if", "reward"), pointer, "the utility rule")
    head = "Utility" if "if" not in rule else f"Utility ({expression(rule['if'], pointer + '/if')})"
    return f"{head}\n{INDENT}reward {expression(rule['reward'], pointer + '/reward')}\nend Utility"


def _function(name: str, component: Any, pointer: str) -> str:
    sig = component.get("@def") if isinstance(component, dict) else None
    if not (isinstance(component, dict) and set(component) == {"@def", "val"}
            and isinstance(sig, list) and len(sig) >= 2 and sig[0] == ""
            and sig[1] == f"`{name}`" and all(is_literal_string(p) for p in sig[2:])):
        raise Unfit(pointer, f"component {name!r} is not a Function (one @def of {name!r})")
    params = [_name(p[1:-1], f"{pointer}/@def/{i + 2}", "the parameter")
              for i, p in enumerate(sig[2:])]
    body = component["val"]
    header = f"Function {_name(name, pointer, 'the Function')}({', '.join(params)})"
    lines = _body(body, f"{pointer}/val", "function", 1)
    return "\n".join([header, *lines, "end Function"])


def _body(stmt: Any, pointer: str, ctx: str, depth: int) -> list[str]:
    """A compiled body: one statement, or ``{"@do": [...]}`` of several."""
    if isinstance(stmt, dict) and set(stmt) == {"@do"} and isinstance(stmt["@do"], list):
        return _statements(stmt["@do"], f"{pointer}/@do", ctx, depth)
    return _statement(stmt, pointer, ctx, depth)


def _statements(stmts: list[Any], pointer: str, ctx: str, depth: int) -> list[str]:
    return [line for i, s in enumerate(stmts) for line in _statement(s, f"{pointer}/{i}", ctx,
                                                                      depth)]


def _action(branch: Any, pointer: str) -> str:
    if not isinstance(branch, dict):
        raise Unfit(pointer, "an Action is a statement")
    rest = {k: v for k, v in branch.items() if k != "if"}
    body = rest.get("@do") if set(rest) == {"@do"} else None
    if "if" in branch and isinstance(body, list) and len(body) == 1 \
            and isinstance(body[0], dict) and mergeable(body[0]):
        # `Action (c)` over one such statement would join c to it: write a block if instead
        return "\n".join(["Action", *_statement(branch, pointer, "action", 1), "end Action"])
    head = "Action" if "if" not in branch else f"Action ({expression(branch['if'], pointer + '/if')})"
    if isinstance(body, list):
        lines = _statements(body, f"{pointer}/@do", "action", 1)
    else:
        lines = _statement(rest, pointer, "action", 1)
    return "\n".join([head, *lines, "end Action"])


def _statement(stmt: Any, pointer: str, ctx: str, depth: int) -> list[str]:
    pad = INDENT * depth
    if not isinstance(stmt, dict):
        raise Unfit(pointer, "a statement is an object")
    rest = {k: v for k, v in stmt.items() if k != "if"}
    if "if" in stmt and set(rest) == {"@do"} and isinstance(rest["@do"], list):
        cond = expression(stmt["if"], f"{pointer}/if")
        body = _statements(rest["@do"], f"{pointer}/@do", ctx, depth + 1)
        return [f"{pad}if {cond} then", *body, f"{pad}end if"]
    if set(stmt) == {"@fork"}:
        return _chain(stmt["@fork"], f"{pointer}/@fork", ctx, depth)
    prefix = f"if {expression(stmt['if'], f'{pointer}/if')} then " if "if" in stmt else ""
    sensed = sensed_name(stmt)
    if sensed is not None and ctx == "action":
        return [f"{pad}{prefix}sense {_name(sensed, pointer, 'the sensed variable')}"]
    if "await" in rest and ctx == "action":
        prefix += f"await {expression(rest.pop('await'), f'{pointer}/await')} then "
        if set(rest) == {"@do"} and isinstance(rest["@do"], list):
            body = _statements(rest["@do"], f"{pointer}/@do", ctx, depth + 1)
            return [pad + prefix.rstrip(), *body, f"{pad}end await"]
    return [pad + prefix + _simple(stmt, rest, pointer, ctx)]


def _simple(stmt: dict[str, Any], rest: dict[str, Any], pointer: str, ctx: str) -> str:
    keys = set(rest)
    if keys == {"@set", "val"}:
        target = rest["@set"]
        if not is_literal_string(target):
            raise Unfit(f"{pointer}/@set", "only a single named variable can be set in text")
        name = _name(target[1:-1], f"{pointer}/@set", "the variable")
        return f"{name} <- {expression(rest['val'], f'{pointer}/val')}"
    if keys == {"@act"} and ctx == "action":
        return "say " + _say(rest["@act"], f"{pointer}/@act")
    if keys == {"@pop"}:
        value = rest["@pop"]
        if value is None:
            return "⊥" if ctx == "action" else "return null"  # stop / return nothing
        return f"return {expression(value, f'{pointer}/@pop')}"
    effect = next((k for k in stmt if k.startswith("@") or k in ("once", "await")), None)
    where = "in a Function" if ctx == "function" else "in an Action"
    raise Unfit(pointer, f"this statement ({effect or 'no effect'}) has no text form {where}")


def _say(payload: Any, pointer: str) -> str:
    if is_literal_string(payload) and is_plain_name(payload[1:-1]):
        return payload[1:-1]
    text = expression(payload, pointer)
    if isinstance(payload, str) and not is_literal_string(payload):
        return f"({text})"  # a bare word after say is a literal; a variable is parenthesised
    return text


def _chain(branches: Any, pointer: str, ctx: str, depth: int) -> list[str]:
    pad = INDENT * depth
    if not isinstance(branches, list) or len(branches) < 2:
        raise Unfit(pointer, "a fork inside an Action is an if … else if … else chain "
                    "of at least two branches")
    lines: list[str] = []
    for i, b in enumerate(branches):
        ptr = f"{pointer}/{i}"
        last = i == len(branches) - 1
        if not (isinstance(b, dict) and "@do" in b and isinstance(b["@do"], list)
                and set(b) <= {"if", "@do"} and ("if" in b or last)):
            raise Unfit(ptr, "each branch of an if chain is {if, @do} (the last may be {@do})")
        if "if" in b:
            cond = expression(b["if"], f"{ptr}/if")
            lines.append(f"{pad}{'if' if i == 0 else 'else if'} {cond} then")
        else:
            lines.append(f"{pad}else")
        lines.extend(_statements(b["@do"], f"{ptr}/@do", ctx, depth + 1))
    return [*lines, f"{pad}end if"]
