"""DMS to DMPL: a recursive-descent parser that writes the DMPL JSON as it goes.

The grammar and its output follow the DMS report and its compiler (docs/text-syntax.md lists
each construct and the few places that differ, always with the same behaviour). Precedence,
loosest first, is the W3C compiler's: ``&&``, ``||``, ``is``, ``in``, comparisons,
``++ + - %``, ``* /``, ``!``, then calls and ``[ ]`` written right after what they apply to.
"""

from __future__ import annotations

from typing import Any

from dmpl_core.dms._lexer import Token
from dmpl_core.errors import TextSyntaxError
from dmpl_core.operators import READ_ONLY_SYMBOLS

MAX_NESTING = 200
STATEMENT_WORDS = frozenset({"if", "else", "fork", "input", "await", "once", "act", "hop", "pop",
                             "run", "use", "def", "component"})
VALUE_WORDS = {"true": True, "false": False, "null": None}
# Binary operators by level, loosest first; "is" is "==" (the W3C compiler's spelling).
_LEVELS: tuple[tuple[str, ...], ...] = (("&&",), ("||",), ("is",), ("in",),
                                        ("<=", ">=", "==", "<", ">", "!="),
                                        ("++", "+", "-", "%"), ("*", "/"))
_WORD_OPS = frozenset({"in", "is"})


def lit(text: str) -> str:
    return f"`{text}`"


class Parser:
    """One DMS file: ``program()`` gives main's statements and any ``component`` blocks."""

    def __init__(self, tokens: list[Token], source: str) -> None:
        self.toks = tokens
        self.i = 0
        self.source = source
        self.depth = 0
        self.components: dict[str, Any] = {}

    # -- tokens ---------------------------------------------------------------------------

    @property
    def tok(self) -> Token:
        return self.toks[self.i]

    def peek(self, k: int = 1) -> Token:
        return self.toks[min(self.i + k, len(self.toks) - 1)]

    def advance(self) -> Token:
        t = self.toks[self.i]
        if t.kind != "EOF":
            self.i += 1
        return t

    def at(self, value: str, kind: str = "OP") -> bool:
        return self.tok.kind == kind and self.tok.value == value

    def at_word(self, word: str) -> bool:
        return self.at(word, "NAME")

    def fail(self, message: str, tok: Token | None = None) -> TextSyntaxError:
        t = tok or self.tok
        text = t.text if t.kind != "EOF" else ""
        return TextSyntaxError(message, t.line, t.column, text[:40], self.source)

    def expect(self, value: str, what: str) -> Token:
        if not self.at(value):
            found = "the end of the file" if self.tok.kind == "EOF" else repr(self.tok.text)
            raise self.fail(f"expected {what}, found {found}")
        return self.advance()

    def name(self, what: str) -> Token:
        t = self.tok
        if t.kind != "NAME":
            raise self.fail(f"expected {what}")
        if t.value in STATEMENT_WORDS or t.value in VALUE_WORDS:
            raise self.fail(f"{t.text!r} is a keyword and cannot be {what}")
        return self.advance()

    def nested(self) -> None:
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise self.fail("nested too deeply")

    # -- statements -----------------------------------------------------------------------

    def program(self) -> list[Any]:
        out: list[Any] = []
        while self.tok.kind != "EOF":
            if self.at_word("component"):
                self.component()
                continue
            out.append(self.statement())
        return out

    def component(self) -> None:
        """Extension: ``component "name" { … }`` keeps a document's components in one file."""
        self.advance()
        t = self.tok
        if t.kind != "STRING":
            raise self.fail('expected the component\'s name in quotes, as in component "math" {')
        self.advance()
        name = str(t.value)
        if name in self.components:
            raise self.fail(f"component {name!r} is defined twice", t)
        self.components[name] = {"@do": self.block()}

    def block(self) -> list[Any]:
        self.expect("{", "'{' to open a block")
        self.nested()
        out: list[Any] = []
        while not self.at("}"):
            if self.tok.kind == "EOF":
                raise self.fail("this block has no closing '}'")
            out.append(self.statement())
        self.advance()
        self.depth -= 1
        return out

    def statement(self) -> Any:
        """One statement; the comment lines right above it become its ``note`` (an extension:
        the W3C compiler drops comments; a note is ignored at run time, so both behave alike)."""
        note = self.tok.note
        stmt = self._statement()
        if note is not None and isinstance(stmt, dict):
            stmt["note"] = note
        return stmt

    def _statement(self) -> Any:
        t = self.tok
        if self.at("#"):
            return self.decorated()
        if t.kind != "NAME":
            raise self.fail("expected a statement (act, if, fork, input, once, run, use, def, "
                            "pop, hop, await, or an assignment such as x = 1)")
        word = t.value
        if word == "if":
            return self.if_chain(None)
        if word == "fork":
            return self.fork(None)
        if word == "input" and self.peek().kind == "OP" and self.peek().value == "->":
            return self.input_block()
        if word == "await":
            self.advance()
            cond = self.expression()
            return {"@do": self.block(), "await": cond}
        if word == "once":
            self.advance()
            return {"@do": self.block(), "once": True}
        if word in ("act", "pop", "hop"):
            self.advance()
            return {f"@{word}": self.expression()}
        if word == "run":
            return self.run()
        if word == "use":
            return self.use()
        if word == "def":
            return self.define()
        if word == "else":
            raise self.fail("'else' must follow the '}' of an if block")
        if word == "component":
            raise self.fail("a component is defined at the top of a file, not inside a block")
        return self.assignment()

    def decorated(self) -> Any:
        hash_tok = self.advance()
        if not self.at("{"):
            raise self.fail("'#' starts a fork strategy such as #{depth: 3}; expected '{'")
        scheme = self.dictionary()
        if self.at_word("if"):
            return self.if_chain(scheme)
        if self.at_word("fork"):
            return self.fork(scheme)
        raise self.fail("a #{…} strategy must come right before 'fork' or 'if'", hash_tok)

    def if_chain(self, scheme: Any) -> Any:
        branches: list[Any] = []
        while True:
            self.advance()  # "if"
            cond = self.expression()
            branches.append({"@do": self.block(), "if": cond})
            if not self.at_word("else"):
                break
            self.advance()
            if self.at_word("if"):
                continue
            branches.append({"@do": self.block()})
            break
        return _fork(branches, scheme)

    def conditions(self, what: str) -> list[Any]:
        """``{ cond { … } _ { … } }``: the branches of a fork, an input or a run."""
        self.expect("{", f"'{{' to open the {what}'s branches")
        self.nested()
        branches: list[Any] = []
        while not self.at("}"):
            if self.tok.kind == "EOF":
                raise self.fail(f"the {what}'s branches have no closing '}}'")
            if self.at_word("if"):
                raise self.fail("conditions do not need an 'if': write the condition alone, "
                                "as in x > 1 { … }")
            note = self.tok.note
            if self.at_word("_"):
                self.advance()
                branch: dict[str, Any] = {"@do": self.block()}
            else:
                cond = self.expression()
                if not self.at("{"):
                    raise self.fail("expected '{' after this branch's condition")
                branch = {"@do": self.block(), "if": cond}
            if note is not None:
                branch["note"] = note
            branches.append(branch)
        self.advance()
        self.depth -= 1
        return branches

    def fork(self, scheme: Any) -> Any:
        self.advance()
        return _fork(self.conditions("fork"), scheme)

    def input_block(self) -> Any:
        self.advance()
        self.advance()  # "->"
        var = self.name("the name of the input's variable")
        branches = [rename(b, str(var.value), "_nlu") for b in self.conditions("input")]
        return {"@fork": branches, "await": ["input"]}

    def run(self) -> Any:
        self.advance()
        target = self.expression(calls=False)
        run: dict[str, Any] = {"@run": target}
        if not self.at("("):
            return {"@do": [run]}
        run["args"] = ["", *self.arguments()]
        out: list[Any] = [run]
        if self.at("->"):
            self.advance()
            var = str(self.name("the name of the result's variable").value)
            if self.at("{"):
                branches = [rename(b, var, "_return") for b in self.conditions("run")]
            else:
                branches = [{"@do": [{"@set": lit(var), "val": "_return"}]}]
            out.append({"@fork": branches, "await": ["return"]})
        return {"@do": out}

    def use(self) -> Any:
        self.advance()
        t = self.tok
        if t.kind != "STRING":
            raise self.fail('expected the component\'s name in quotes, as in use "math" import _')
        self.advance()
        out: dict[str, Any] = {"@use": lit(str(t.value))}
        if self.at_word("import"):
            self.advance()
            names = [lit(self._import_name())]
            while self.at(","):
                self.advance()
                names.append(lit(self._import_name()))
            out["import"] = ["", *names]
        return out

    def _import_name(self) -> str:
        if self.at_word("_"):
            return str(self.advance().value)
        return str(self.name("a name to import (or _ for all)").value)

    def define(self) -> Any:
        self.advance()
        fname = self.name("a function name")
        self.expect("(", "'(' after the function's name")
        params: list[str] = []
        while not self.at(")"):
            p = self.name("a parameter name")
            if p.value in params:
                raise self.fail(f"parameter {p.text!r} appears twice", p)
            params.append(str(p.value))
            if not self.at(")"):
                self.expect(",", "',' or ')' in the parameter list")
        self.advance()
        return {"@def": ["", lit(str(fname.value)), *(lit(p) for p in params)],
                "val": {"@do": self.block()}}

    def assignment(self) -> Any:
        first = self.tok
        targets = [self._target()]
        while self.at(","):
            self.advance()
            targets.append(self._target())
        if not self.at("="):
            if len(targets) == 1 and not targets[0][1] and self.at("("):
                raise self.fail("a call is not a statement: write act f(…) to say its value, "
                                "or x = f(…) to keep it", first)
            raise self.fail("expected a statement (act, if, fork, input, once, run, use, def, "
                            "pop, hop, await, or an assignment such as x = 1)", first)
        self.advance()
        value = self.expression()
        if len(targets) == 1:
            name, keys = targets[0]
            if keys:  # a[k1][k2] = v: the W3C compiler's edit reference
                return {"@set": lit(name), "val": ["edit", name, value, *keys]}
            return {"@set": lit(name), "val": value}
        for name, keys in targets:
            if keys:
                raise self.fail(f"{name}[…] cannot be one of several names set at once", first)
        return {"@set": ["", *(lit(n) for n, _ in targets)], "val": value}

    def _target(self) -> tuple[str, list[Any]]:
        t = self.name("the name of a variable to set")
        if t.value in READ_ONLY_SYMBOLS:
            raise self.fail(f"{t.text!r} is set by the runtime and cannot be assigned", t)
        keys: list[Any] = []
        while self.at("[") and not self.tok.spaced:
            self.advance()
            keys.append(self.expression())
            self.expect("]", "']'")
        return str(t.value), keys

    # -- expressions ----------------------------------------------------------------------

    def expression(self, calls: bool = True) -> Any:
        self.nested()
        value = self.binary(0, calls)
        self.depth -= 1
        return value

    def binary(self, level: int, calls: bool) -> Any:
        if level == len(_LEVELS):
            return self.unary(calls)
        ops = _LEVELS[level]
        left = self.binary(level + 1, calls)
        while True:
            t = self.tok
            word = t.kind == "NAME" and t.value in _WORD_OPS
            if not ((t.kind == "OP" or word) and t.value in ops):
                return left
            self.advance()
            right = self.binary(level + 1, calls)
            left = ["==" if t.value == "is" else t.value, left, right]

    def unary(self, calls: bool) -> Any:
        if self.at("!"):
            self.advance()
            self.nested()
            value = ["!", self.unary(calls)]
            self.depth -= 1
            return value
        if self.at("-"):
            minus = self.advance()
            if self.tok.kind == "NUMBER" and not self.tok.spaced:
                return -_number(self.advance())
            self.nested()
            value = ["-", self.unary(calls)]
            self.depth -= 1
            if value[1] is None:
                raise self.fail("expected a value after '-'", minus)
            return value
        return self.postfix(calls)

    def postfix(self, calls: bool) -> Any:
        value = self.primary()
        while not self.tok.spaced:
            if self.at("["):
                self.advance()
                key = self.expression()
                self.expect("]", "']' to close the index")
                value = ["get", key, value]
            elif self.at("(") and calls:
                args = self.arguments()
                if value == "exists":
                    if len(args) != 1:
                        raise self.fail("exists takes one name, as in exists(\"count\")")
                    value = ["?", args[0]]
                else:
                    value = [value, *args]
            else:
                break
        return value

    def arguments(self) -> list[Any]:
        self.expect("(", "'('")
        args: list[Any] = []
        while not self.at(")"):
            args.append(self.expression())
            if not self.at(")"):
                self.expect(",", "',' or ')' between the arguments")
        self.advance()
        return args

    def primary(self) -> Any:
        t = self.tok
        if t.kind == "NUMBER":
            self.advance()
            return _number(t)
        if t.kind == "STRING":
            self.advance()
            return lit(str(t.value))
        if t.kind == "NAME":
            if t.value in VALUE_WORDS:
                self.advance()
                return VALUE_WORDS[str(t.value)]
            if t.value in STATEMENT_WORDS and t.value != "input":
                raise self.fail(f"{t.text!r} starts a statement; a value was expected here")
            self.advance()
            return str(t.value)
        if self.at("("):
            self.advance()
            value = self.expression()
            self.expect(")", "')' to close the parenthesis")
            return value
        if self.at("["):
            self.advance()
            items: list[Any] = []
            while not self.at("]"):
                items.append(self.expression())
                if not self.at("]"):
                    self.expect(",", "',' or ']' in the list")
            self.advance()
            return ["", *items]
        if self.at("{"):
            return self.dictionary()
        found = "the end of the file" if t.kind == "EOF" else repr(t.text)
        raise self.fail(f"expected a value, found {found}")

    def dictionary(self) -> dict[str, Any]:
        self.expect("{", "'{'")
        out: dict[str, Any] = {}
        while not self.at("}"):
            t = self.tok
            if t.kind == "STRING" or t.kind == "NAME":
                key = str(t.value)
            elif t.kind == "NUMBER" and t.text.isdigit():
                key = t.text
            else:
                raise self.fail("expected a key (a word or a quoted string) in the dictionary")
            self.advance()
            if lit(key) in out:
                raise self.fail(f"the key {key!r} appears twice", t)
            self.expect(":", "':' after the key")
            out[lit(key)] = self.expression()
            if not self.at("}"):
                self.expect(",", "',' or '}' in the dictionary")
        self.advance()
        return out


def _number(t: Token) -> int | float:
    v = t.value
    # The W3C compiler (JavaScript) writes 2.0 as 2; so does this one, so both behave the same.
    if type(v) is float and v.is_integer() and abs(v) < 2**53:
        return int(v)
    assert isinstance(v, int | float)
    return v


def _fork(branches: list[Any], scheme: Any) -> dict[str, Any]:
    out: dict[str, Any] = {"@fork": branches}
    if scheme is not None:
        out["scheme"] = scheme
    return out


def rename(node: Any, old: str, new: str) -> Any:
    """Every symbol ``old`` in a compiled subtree read as ``new`` (how the W3C compiler binds
    ``input -> x`` and ``run … -> x``: ``x`` is the runtime's ``_nlu`` / ``_return``)."""
    if type(node) is str:
        return new if node == old else node
    if type(node) is list:
        return [rename(x, old, new) for x in node]
    if type(node) is dict:
        return {k: rename(v, old, new) for k, v in node.items()}
    return node
