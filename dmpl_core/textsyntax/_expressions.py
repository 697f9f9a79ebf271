"""Expressions and literals of the text syntax, parsed straight to DMPL JSON."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from dmpl_core.errors import TextSyntaxError
from dmpl_core.textsyntax._lexer import Token
from dmpl_core.textsyntax._names import RESERVED

MAX_NESTING = 50  # keeps recursion far below Python's limit; deeper text is an error
_COMPARISONS = {"==": "==", "!=": "!=", "<": "<", "<=": "<=", ">": ">", ">=": ">=",
                "|": "|", "in": "in"}
_ADDITIVE = {"+": "+", "-": "-"}
_MULTIPLICATIVE = {"*": "*", "/": "/", "//": "//", "%": "%"}
_VARIADIC = frozenset(("+", "*", "&&", "||"))
_VALUES: dict[str, Any] = {"true": True, "false": False, "null": None}


def describe(tok: Token) -> str:
    """How a token is named in a message."""
    if tok.kind == "NEWLINE":
        return "the end of the line"
    if tok.kind == "EOF":
        return "the end of the file"
    return repr(tok.text)


class TokenStream:
    """A cursor over tokens with the error helpers every parser part shares."""

    def __init__(self, tokens: list[Token], source: str) -> None:
        self.tokens = tokens
        self.pos = 0
        self.source = source
        self.nesting = 0
        self.symbols: list[Token] = []  # names read as variables
        self.calls: list[tuple[Token, int]] = []  # (callee name, argument count)

    def peek(self, ahead: int = 0) -> Token:
        return self.tokens[min(self.pos + ahead, len(self.tokens) - 1)]

    def next(self) -> Token:
        tok = self.peek()
        self.pos = min(self.pos + 1, len(self.tokens) - 1)
        return tok

    def error(self, message: str, tok: Token | None = None) -> TextSyntaxError:
        tok = tok or self.peek()
        text = "" if tok.kind in ("NEWLINE", "EOF") else tok.text[:40]
        return TextSyntaxError(message, tok.line, tok.column, text, self.source)

    def at_op(self, *ops: str) -> bool:
        tok = self.peek()
        return tok.kind == "OP" and tok.value in ops

    def at_word(self, *words: str) -> bool:
        tok = self.peek()
        return tok.kind == "NAME" and tok.value in words

    def expect_op(self, op: str, context: str) -> Token:
        if not self.at_op(op):
            raise self.error(f"expected {op!r} {context}, found {describe(self.peek())}")
        return self.next()

    def expect_word(self, word: str, context: str) -> Token:
        if not self.at_word(word):
            raise self.error(f"expected {word!r} {context}, found {describe(self.peek())}")
        return self.next()

    def expect_line_end(self, context: str) -> None:
        if self.peek().kind == "EOF":
            return
        if self.peek().kind != "NEWLINE":
            raise self.error(f"unexpected {describe(self.peek())} {context}; "
                             "start a new line")
        self.next()

    def skip_newlines(self) -> None:
        while self.peek().kind == "NEWLINE":
            self.next()

    def name(self, context: str) -> Token:
        tok = self.peek()
        if tok.kind != "NAME" or tok.value in RESERVED:
            what = f"the reserved word {tok.text!r}" if tok.kind == "NAME" else describe(tok)
            raise self.error(f"expected a name {context}, found {what}")
        return self.next()

    def enter(self) -> None:
        """One level deeper (brackets, prefix operators, nested ifs); bounded."""
        self.nesting += 1
        if self.nesting > MAX_NESTING:
            raise self.error(f"nested more than {MAX_NESTING} levels deep")

    # -- expressions -------------------------------------------------------------------

    def expression(self) -> Any:
        """``or`` < ``and`` < ``not`` < comparison < ``+ -`` < ``* / // %`` < unary."""
        return self._chain(self._and, {"or": "||", "||": "||"})

    def _and(self) -> Any:
        return self._chain(self._not, {"and": "&&", "&&": "&&"})

    def _match(self, table: dict[str, str]) -> str | None:
        tok = self.peek()
        if tok.kind in ("OP", "NAME") and isinstance(tok.value, str) and tok.value in table:
            self.next()
            return table[tok.value]
        return None

    def _chain(self, operand: Callable[[], Any], table: dict[str, str]) -> Any:
        # `a + b + c` is one variadic ["+", a, b, c]; `(a + b) + c` keeps its nesting.
        left = operand()
        made: list[Any] | None = None
        while (op := self._match(table)) is not None:
            right = operand()
            if op in _VARIADIC and made is not None and made is left and made[0] == op:
                made.append(right)
            else:
                made = [op, left, right]
                left = made
        return left

    def _not(self) -> Any:
        if self._match({"not": "!", "!": "!"}) is not None:
            self.enter()
            inner = self._not()
            self.nesting -= 1
            return ["!", inner]
        return self._comparison()

    def _comparison(self) -> Any:
        left = self._chain(self._term, _ADDITIVE)
        if self.at_op("="):
            raise self.error("'=' is not an operator: write '==' to compare or '<-' to assign")
        if self.at_op("<-"):
            raise self.error("'<-' assigns only at the start of a statement "
                             "(for 'less than a negative number' write '< -')")
        op = self._match(_COMPARISONS)
        if op is None:
            return left
        right = self._chain(self._term, _ADDITIVE)
        if self.peek().kind in ("OP", "NAME") and self.peek().value in _COMPARISONS:
            raise self.error("comparisons do not chain: join them with 'and'")
        return [op, left, right]

    def _term(self) -> Any:
        return self._chain(self._unary, _MULTIPLICATIVE)

    def _unary(self) -> Any:
        if self.at_op("-", "+"):
            sign = self.next().value
            if self.peek().kind == "NUMBER":
                number: Any = self.next().value
                return -number if sign == "-" else number
            self.enter()
            inner = self._unary()
            self.nesting -= 1
            return ["-", inner] if sign == "-" else inner
        return self._primary()

    def _primary(self) -> Any:
        tok = self.peek()
        if tok.kind == "NUMBER":
            return self.next().value
        if tok.kind == "STRING":
            return f"`{self.next().value}`"
        if tok.kind == "NAME":
            return self._name_primary(tok)
        if tok.kind == "OP" and tok.value in ("(", "["):
            self.enter()
            self.next()
            if tok.value == "(":
                value = self.expression()
                self.expect_op(")", "to close the parenthesis")
            else:
                value = ["", *self._arguments("]")]
            self.nesting -= 1
            return value
        raise self.error(f"expected an expression, found {describe(tok)}")

    def _name_primary(self, tok: Token) -> Any:
        word = str(tok.value)
        if word in _VALUES:
            self.next()
            return _VALUES[word]
        is_call = self.peek(1).kind == "OP" and self.peek(1).value == "("
        if word in RESERVED and not (word == "return" and is_call):
            raise self.error(f"the reserved word {tok.text!r} cannot start an expression")
        self.next()
        if not is_call:
            self.symbols.append(tok)
            return word
        self.enter()
        self.next()
        args = self._arguments(")")
        self.nesting -= 1
        self.calls.append((tok, len(args)))
        return [word, *args]

    def _arguments(self, closer: str) -> list[Any]:
        args: list[Any] = []
        if self.at_op(closer):
            self.next()
            return args
        while True:
            args.append(self.expression())
            if self.at_op(","):
                self.next()
                continue
            self.expect_op(closer, "or ',' between items")
            return args

    # -- literals (Initialize values and utility points: taken as written) ------------

    def literal(self, context: str) -> Any:
        tok = self.peek()
        if tok.kind == "NUMBER":
            return self.next().value
        if tok.kind == "OP" and tok.value == "-" and self.peek(1).kind == "NUMBER":
            self.next()
            return -self.next().value  # type: ignore[operator]
        if tok.kind == "STRING":
            return self.next().value
        if tok.kind == "NAME" and tok.value in _VALUES:
            return _VALUES[str(self.next().value)]
        if tok.kind == "OP" and tok.value in ("[", "{"):
            self.enter()
            self.next()
            value = self._list_literal(context) if tok.value == "[" else self._dict_literal(context)
            self.nesting -= 1
            return value
        raise self.error(f"{context} are taken as written: expected a number, a \"string\", "
                         f"true, false, null, a [list] or a {{dictionary}}, "
                         f"found {describe(tok)}")

    def _list_literal(self, context: str) -> list[Any]:
        items: list[Any] = []
        while not self.at_op("]"):
            items.append(self.literal(context))
            if not self.at_op("]"):
                self.expect_op(",", "between list items")
        self.next()
        return items

    def _dict_literal(self, context: str) -> dict[str, Any]:
        items: dict[str, Any] = {}
        while not self.at_op("}"):
            key_tok = self.peek()
            if key_tok.kind != "STRING":
                raise self.error(f"a dictionary key is a \"string\", found {describe(key_tok)}")
            self.next()
            self.expect_op(":", "after a dictionary key")
            items[str(key_tok.value)] = self.literal(context)
            if not self.at_op("}"):
                self.expect_op(",", "between dictionary entries")
        self.next()
        return items
