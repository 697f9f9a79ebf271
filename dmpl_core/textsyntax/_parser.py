"""Blocks and statements of the text syntax (appendix A), parsed to DMPL JSON pieces."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from dmpl_core.textsyntax._expressions import TokenStream, describe
from dmpl_core.textsyntax._lexer import Token
from dmpl_core.textsyntax._names import BLOCKS, RESERVED
from dmpl_core.textsyntax._statements import (
    merge_await,
    merge_if,
    mergeable,
    sense_statement,
    set_statement,
)

DEFAULT_DEPTH = 3


@dataclass
class FunctionDef:
    """A ``Function name(params) … end Function`` block."""

    token: Token
    params: list[Token]
    body: list[dict[str, Any]]
    calls: list[tuple[Token, int]]


@dataclass
class Parsed:
    """Everything a text file declares, in document order."""

    meta: dict[str, str] = field(default_factory=dict)  # name, description
    fluents: dict[str, Any] | None = None
    intents: dict[str, list[str]] = field(default_factory=dict)
    utility: list[dict[str, Any]] = field(default_factory=list)
    actions: list[dict[str, Any]] = field(default_factory=list)
    functions: list[FunctionDef] = field(default_factory=list)
    scheme: dict[str, Any] | None = field(default_factory=lambda: {"depth": DEFAULT_DEPTH})
    assigned: list[Token] = field(default_factory=list)  # names given values anywhere
    symbols: list[Token] = field(default_factory=list)
    calls: list[tuple[Token, int]] = field(default_factory=list)


class Parser(TokenStream):
    """Recursive descent over the token stream; one method per construct."""

    def __init__(self, tokens: list[Token], source: str) -> None:
        super().__init__(tokens, source)
        self.out = Parsed()
        self._seen: dict[str, Token] = {}  # Initialize / Plan: where first given

    def program(self) -> Parsed:
        while True:
            self.skip_newlines()
            tok = self.peek()
            if tok.kind == "EOF":
                break
            handler = {"Name": self._meta, "Description": self._meta,
                       "Initialize": self._initialize, "Intent": self._intent,
                       "Utility": self._utility,
                       "Action": self._action, "Function": self._function,
                       "Plan": self._plan}.get(str(tok.value)) if tok.kind == "NAME" else None
            if handler is None:
                raise self._top_level_error(tok)
            handler()
        self.out.symbols = self.symbols
        self.out.calls = self.calls
        return self.out

    def _top_level_error(self, tok: Token) -> Exception:
        if tok.kind == "NAME" and tok.value == "end":
            block = self.peek(1)
            return self.error(f"'end {block.text}' closes no open block", tok)
        near = _near_block(str(tok.value)) if tok.kind == "NAME" else None
        hint = f" (did you mean {near!r}?)" if near else ""
        return self.error(f"unknown keyword {tok.text!r}{hint}: a program is made of "
                          "Name, Description, Initialize, Intent, Utility, Action, Function and Plan", tok)

    def _once(self, tok: Token) -> None:
        first = self._seen.get(str(tok.value))
        if first is not None:
            raise self.error(f"a second {tok.value} (the first is at line {first.line})", tok)
        self._seen[str(tok.value)] = tok

    def _end(self, opener: Token, block: str) -> None:
        """Consume ``end <block>`` or explain what is wrong with the block's end."""
        tok = self.peek()
        if tok.kind == "EOF":
            raise self.error(f"{opener.text} opened at line {opener.line} has no 'end {block}'",
                             opener)
        if tok.kind == "NAME" and tok.value == "end":
            closing = self.peek(1)
            if closing.kind == "NAME" and closing.value == block:
                self.next()
                self.next()
                self.expect_line_end(f"after 'end {block}'")
                return
            raise self.error(f"'end {closing.text}' does not close the open {block} "
                             f"(opened at line {opener.line}); write 'end {block}'", tok)
        if tok.kind == "NAME" and tok.value in BLOCKS:
            raise self.error(f"{tok.text} inside the {block} opened at line {opener.line}: "
                             f"is 'end {block}' missing?", tok)
        raise self.error(f"expected 'end {block}' for the {block} opened at line "
                         f"{opener.line}, found {describe(tok)}", tok)

    # -- top-level blocks --------------------------------------------------------------

    def _initialize(self) -> None:
        opener = self.next()
        self._once(opener)
        self.expect_line_end("after Initialize")
        fluents: dict[str, Any] = {}
        given: dict[str, Token] = {}
        while True:
            self.skip_newlines()
            if not (self.peek().kind == "NAME" and self.peek().value not in RESERVED):
                break
            name = self.next()
            if name.value in given:
                raise self.error(f"{name.text!r} is already initialised at line "
                                 f"{given[str(name.value)].line}", name)
            self.expect_op("<-", f"after {name.text!r} (Initialize holds 'name <- value' lines)")
            fluents[str(name.value)] = self.literal("Initialize values")
            self.expect_line_end("after an Initialize value (values are not evaluated)")
            given[str(name.value)] = name
            self.out.assigned.append(name)
        self._end(opener, "Initialize")
        self.out.fluents = fluents

    def _meta(self) -> None:
        opener = self.next()
        self._once(opener)
        tok = self.peek()
        if tok.kind != "STRING":
            raise self.error(f"{opener.text} is followed by a \"string\", found {describe(tok)}")
        self.next()
        self.expect_line_end(f"after the {opener.text}")
        self.out.meta[str(opener.value).lower()] = str(tok.value)

    def _intent(self) -> None:
        opener = self.next()
        label = self.name("after Intent (the intent's label)")
        if label.value in self.out.intents:
            raise self.error(f"intent {label.text!r} is already defined", label)
        self.expect_line_end("after the intent's label (examples follow, one per line)")
        examples: list[str] = []
        while True:
            self.skip_newlines()
            if self.peek().kind != "STRING":
                break
            examples.append(str(self.next().value))
            self.expect_line_end("after an example (one \"example\" per line)")
        self._end(opener, "Intent")
        self.out.intents[str(label.value)] = examples

    def _condition(self, opener: Token) -> tuple[bool, Any]:
        """The optional ``(cond)`` after a Utility or Action keyword: (present, cond)."""
        if not self.at_op("("):
            return False, None
        self.next()
        cond = self.expression()
        self.expect_op(")", f"to close the condition of the {opener.text}")
        return True, cond

    def _utility(self) -> None:
        opener = self.next()
        if self.at_word("fluent"):
            self.next()
            name = self.name("after 'Utility fluent'")
            self.symbols.append(name)
            self.skip_newlines()
            self.expect_word("points", "in a 'Utility fluent' block")
            points = self.literal("Utility points")
            if not _is_points(points):
                raise self.error("points are a list of [value, utility] number pairs", name)
            rule: dict[str, Any] = {"fluent": name.value, "points": points}
        else:
            if not self.at_op("(") and self.peek().kind not in ("NEWLINE", "EOF"):
                raise self.error("write the Utility's condition in parentheses: Utility (cond)")
            has_cond, cond = self._condition(opener)
            self.skip_newlines()
            self.expect_word("reward", "in a Utility block ('reward expr')")
            reward = self.expression()
            rule = {"if": cond, "reward": reward} if has_cond else {"reward": reward}
        self.skip_newlines()
        self._end(opener, "Utility")
        self.out.utility.append(rule)

    def _action(self) -> None:
        opener = self.next()
        if not self.at_op("(") and self.peek().kind not in ("NEWLINE", "EOF"):
            raise self.error("write the Action's condition in parentheses: Action (cond)")
        has_cond, cond = self._condition(opener)
        self.expect_line_end(f"after the condition of the {opener.text}")
        body = self._body(opener, "Action", "action")
        self._end(opener, "Action")
        if len(body) == 1 and (not has_cond or mergeable(body[0])):
            branch = merge_if(cond, body[0]) if has_cond else body[0]
        else:
            branch = {"if": cond, "@do": body} if has_cond else {"@do": body}
        self.out.actions.append(branch)

    def _function(self) -> None:
        opener = self.next()
        name = self.name("after Function")
        self.expect_op("(", f"after the name of Function {name.text!r}")
        params: list[Token] = []
        while not self.at_op(")"):
            params.append(self.name(f"as a parameter of {name.text!r}"))
            if not self.at_op(")"):
                self.expect_op(",", "between parameters")
        self.next()
        self.expect_line_end(f"after the parameters of {name.text!r}")
        calls_before = len(self.calls)
        body = self._body(opener, "Function", "function")
        self._end(opener, "Function")
        self.out.functions.append(FunctionDef(name, params, body, self.calls[calls_before:]))

    def _plan(self) -> None:
        opener = self.next()
        self._once(opener)
        word = self.name("after Plan (depth N, greedy, random or mcts iterations K depth D)")
        scheme: dict[str, Any] | None
        if word.value == "depth":
            scheme = {"depth": self._positive_int("depth")}
        elif word.value == "greedy":
            scheme = None
        elif word.value == "random":
            scheme = {"random": True}
        elif word.value == "mcts":
            self.expect_word("iterations", "after 'Plan mcts'")
            iterations = self._positive_int("iterations")
            self.expect_word("depth", "after the MCTS iterations")
            scheme = {"mcts": {"iterations": iterations, "depth": self._positive_int("depth")}}
        else:
            raise self.error(f"unknown plan {word.text!r}: write Plan depth N, Plan greedy, "
                             "Plan random or Plan mcts iterations K depth D", word)
        self.expect_line_end("after the Plan")
        self.out.scheme = scheme

    def _positive_int(self, what: str) -> int:
        tok = self.peek()
        if tok.kind != "NUMBER" or not isinstance(tok.value, int) or tok.value < 1:
            raise self.error(f"{what} is a whole number of at least 1, found {describe(tok)}")
        self.next()
        return tok.value

    # -- statements ----------------------------------------------------------------------

    def _body(self, opener: Token, block: str, ctx: str, allow_else: bool = False
              ) -> list[dict[str, Any]]:
        """Statements up to (not including) ``end``, or ``else`` in a block ``if``."""
        body: list[dict[str, Any]] = []
        while True:
            self.skip_newlines()
            tok = self.peek()
            if tok.kind == "EOF" or (tok.kind == "NAME" and tok.value in ("end", *BLOCKS)):
                return body
            if tok.kind == "NAME" and tok.value == "else":
                if allow_else:
                    return body
                raise self.error("'else' with no open 'if … then' block before it", tok)
            body.append(self._statement(ctx))

    def _statement(self, ctx: str) -> dict[str, Any]:
        tok = self.peek()
        word = str(tok.value) if tok.kind == "NAME" else ""
        if word in ("say", "sense", "await") and ctx == "function":
            raise self.error(f"'{word}' is not allowed in a Function: functions are pure "
                             "(they compute a value; say, sense and await belong in Actions)",
                             tok)
        if word == "await":
            return self._await(ctx)
        if word == "say":
            return self._say()
        if word == "sense":
            self.next()
            target = self.name("after sense (the variable that receives the input)")
            self.expect_line_end("after 'sense name'")
            self.out.assigned.append(target)
            return sense_statement(str(target.value))
        if word == "if":
            return self._if(ctx)
        if word == "return":
            self.next()
            value = None if self.peek().kind in ("NEWLINE", "EOF") else self.expression()
            self.expect_line_end("after return")
            return {"@pop": value}
        if word == "null":
            self.next()
            self.expect_line_end("after ⊥ (stop)")
            return {"@pop": None}
        if tok.kind == "NAME" and word not in RESERVED and self.peek(1).kind == "OP" \
                and self.peek(1).value == "<-":
            self.next()
            self.next()
            value = self.expression()
            self.expect_line_end("after an assignment")
            self.out.assigned.append(tok)
            return set_statement(word, value)
        raise self._statement_error(tok)

    def _statement_error(self, tok: Token) -> Exception:
        if tok.kind == "NAME" and tok.value not in RESERVED:
            near = _near(str(tok.value), ("say", "sense", "await", "if", "return"))
            if near:
                return self.error(f"unknown statement {tok.text!r} (did you mean {near!r}?)", tok)
            return self.error(f"expected '<-' after {tok.text!r} (a statement is say, sense, "
                              "name <- expr, if … then, await … then, return or ⊥)", self.peek(1))
        return self.error(f"a statement cannot start with {describe(tok)} (a statement is say, "
                          "sense, name <- expr, if … then, await … then, return or ⊥)", tok)

    def _say(self) -> dict[str, Any]:
        self.next()
        tok = self.peek()
        if tok.kind in ("NEWLINE", "EOF"):
            raise self.error("say needs something to say: a word, a \"string\" or (expr)")
        if tok.kind == "NAME" and tok.value not in RESERVED \
                and self.peek(1).kind in ("NEWLINE", "EOF"):
            self.next()
            payload: Any = f"`{tok.value}`"  # a bare word is the act's name, not a variable
        else:
            payload = self.expression()
        self.expect_line_end("after what to say")
        return {"@act": payload}

    def _await(self, ctx: str) -> dict[str, Any]:
        self.enter()
        opener = self.next()
        cond = self.expression()
        self.expect_word("then", "after the condition of await")
        if self.peek().kind not in ("NEWLINE", "EOF"):
            stmt = merge_await(cond, self._statement(ctx))
        else:
            body = self._body(opener, "await", ctx)
            self._end(opener, "await")
            stmt = {"await": cond, "@do": body}
        self.nesting -= 1
        return stmt

    def _if(self, ctx: str) -> dict[str, Any]:
        self.enter()
        stmt = self._if_body(ctx)
        self.nesting -= 1
        return stmt

    def _if_body(self, ctx: str) -> dict[str, Any]:
        opener = self.next()
        cond = self.expression()
        self.expect_word("then", "after the condition of if")
        if self.peek().kind not in ("NEWLINE", "EOF"):
            return merge_if(cond, self._statement(ctx))
        branches: list[dict[str, Any]] = []
        has_cond = True
        while True:
            body = self._body(opener, "if", ctx, allow_else=has_cond)
            branches.append({"if": cond, "@do": body} if has_cond else {"@do": body})
            if not self.at_word("else"):
                break
            self.next()
            has_cond = self.at_word("if")
            if has_cond:
                self.next()
                cond = self.expression()
                self.expect_word("then", "after the condition of else if")
            self.expect_line_end("after else (the branch starts on the next line)")
        self._end(opener, "if")
        return branches[0] if len(branches) == 1 else {"@fork": branches}


def _is_points(value: Any) -> bool:
    def number(x: Any) -> bool:
        return isinstance(x, int | float) and not isinstance(x, bool)
    return isinstance(value, list) and all(
        isinstance(p, list) and len(p) == 2 and number(p[0]) and number(p[1]) for p in value)


def _near(word: str, options: tuple[str, ...]) -> str | None:
    import difflib

    folded = {o.casefold(): o for o in options}
    if word.casefold() in folded:
        return folded[word.casefold()]
    hits = difflib.get_close_matches(word.casefold(), list(folded), n=1, cutoff=0.6)
    return folded[hits[0]] if hits else None


def _near_block(word: str) -> str | None:
    return _near(word, (*BLOCKS, "end"))
