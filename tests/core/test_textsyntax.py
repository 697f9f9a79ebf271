"""The appendix A text syntax: compiler, errors, formatter round trip, examples, CLI."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dmpl_core.errors import TextSyntaxError, ValidationError
from dmpl_core.textsyntax import DEFAULT_DEPTH, compile_text, format_document
from dmpl_core.textsyntax._statements import same_json, sense_statement

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def expr(text: str) -> Any:
    """The compiled condition of ``Utility (text)``."""
    doc = compile_text(f"Utility ({text})\n  reward 1\nend Utility\n")
    return doc["utility"][0]["if"]


def action(body: str, cond: str = "") -> Any:
    """The one branch compiled from an Action with ``body``."""
    head = f"Action ({cond})" if cond else "Action"
    return compile_text(f"{head}\n{body}\nend Action\n")["main"]["@fork"][0]


def syntax_error(text: str) -> TextSyntaxError:
    with pytest.raises(TextSyntaxError) as info:
        compile_text(text, "t.dmpl")
    return info.value


# -- expressions -----------------------------------------------------------------------

@pytest.mark.parametrize(("text", "expected"), [
    ("a + b", ["+", "a", "b"]),
    ("a + b + c", ["+", "a", "b", "c"]),
    ("(a + b) + c", ["+", ["+", "a", "b"], "c"]),
    ("a - b - c", ["-", ["-", "a", "b"], "c"]),
    ("a - (b - c)", ["-", "a", ["-", "b", "c"]]),
    ("a + b * c", ["+", "a", ["*", "b", "c"]]),
    ("a − b", ["-", "a", "b"]),
    ("a // 2 % 3", ["%", ["//", "a", 2], 3]),
    ("-5", -5),
    ("-x", ["-", "x"]),
    ("-(5)", ["-", 5]),
    ("+c", "c"),
    ("1 / c", ["/", 1, "c"]),
    ("2.5", 2.5),
    (".5", 0.5),
    ("1e3", 1000.0),
    ("c | a0", ["|", "c", "a0"]),
    ("c | a0 and c | b0", ["&&", ["|", "c", "a0"], ["|", "c", "b0"]]),
    ("a or b and c", ["||", "a", ["&&", "b", "c"]]),
    ("a && b && c", ["&&", "a", "b", "c"]),
    ("not greeted", ["!", "greeted"]),
    ("not a == b", ["!", ["==", "a", "b"]]),
    ("¬a ∧ b", ["&&", ["!", "a"], "b"]),
    ("x ≠ ⊥", ["!=", "x", None]),
    ("x != null", ["!=", "x", None]),
    ("x == _|_", ["==", "x", None]),
    ("a <= b", ["<=", "a", "b"]),
    ("a ≥ b", [">=", "a", "b"]),
    ("a < -5", ["<", "a", -5]),
    ("x in l", ["in", "x", "l"]),
    ('"hello" + name', ["+", "`hello`", "name"]),
    ('"say \\"hi\\""', '`say "hi"`'),
    ("true", True),
    ("[1, a, \"s\"]", ["", 1, "a", "`s`"]),
    ("[]", [""]),
    ("len(l) > 2", [">", ["len", "l"], 2]),
    ("get(0, k)", ["get", 0, "k"]),
    ("input()", ["input"]),
    ('input("yes")', ["input", "`yes`"]),
    ("return(1)", ["return", 1]),
    ("question.cake-type", "question.cake-type"),
    ("known_cake-type", "known_cake-type"),
    ("a-1", ["-", "a", 1]),
    ("(a\n + b)", ["+", "a", "b"]),
])
def test_expression_compiles_to_dmpl_arrays(text: str, expected: Any) -> None:
    assert same_json(expr(text), expected)


def test_ints_stay_ints_and_floats_stay_floats() -> None:
    assert type(expr("3")) is int
    assert type(expr("3.0")) is float


# -- statements and blocks -------------------------------------------------------------

def test_say_bare_word_is_the_literal_and_parentheses_make_an_expression() -> None:
    assert action("say greeting") == {"@act": "`greeting`"}
    assert action("say question.cake-type") == {"@act": "`question.cake-type`"}
    assert action('say "Hello there"') == {"@act": "`Hello there`"}
    assert action("say (name)") == {"@act": "name"}
    assert action('say "Your " + cake') == {"@act": ["+", "`Your `", "cake"]}
    assert action("say 4") == {"@act": 4}


def test_sense_stores_intent_or_text_through_a_greedy_fork() -> None:
    stmt = action("sense cake-type")
    assert stmt == sense_statement("cake-type")
    assert stmt["await"] == ["input"]
    first, second = stmt["@fork"]
    assert first["if"] == ["!=", ["get", "`intent`", "_input"], None]
    assert first["val"] == ["get", "`intent`", "_input"]
    assert second == {"@set": "`cake-type`", "val": ["get", "`text`", "_input"]}


def test_action_condition_joins_a_single_statement_or_guards_a_do() -> None:
    assert action("x <- 1", "a") == {"if": "a", "@set": "`x`", "val": 1}
    assert action("x <- 1\ny <- 2", "a") == {
        "if": "a", "@do": [{"@set": "`x`", "val": 1}, {"@set": "`y`", "val": 2}]}
    assert action("if b then x <- 1", "a") == {
        "if": "a", "@do": [{"if": "b", "@set": "`x`", "val": 1}]}
    assert action("", "a") == {"if": "a", "@do": []}


def test_if_forms() -> None:
    assert action("if a then say hi") == {"if": "a", "@act": "`hi`"}
    assert action("if a then\n  say hi\n  x <- 1\nend if") == {
        "if": "a", "@do": [{"@act": "`hi`"}, {"@set": "`x`", "val": 1}]}
    chain = action("if a then\n say one\nelse if b then\n say two\nelse\n say three\nend if")
    assert chain == {"@fork": [{"if": "a", "@do": [{"@act": "`one`"}]},
                               {"if": "b", "@do": [{"@act": "`two`"}]},
                               {"@do": [{"@act": "`three`"}]}]}
    assert action("if a then if b then x <- 1") == {
        "if": "a", "@do": [{"if": "b", "@set": "`x`", "val": 1}]}


def test_await_forms() -> None:
    get_text = ["get", "`text`", "_input"]
    assert action("await input() then x <- get(\"text\", _input)") == {
        "await": ["input"], "@set": "`x`", "val": get_text}
    assert action("await input() then\n  say ok\n  x <- 1\nend await") == {
        "await": ["input"], "@do": [{"@act": "`ok`"}, {"@set": "`x`", "val": 1}]}
    # an inner `if` is checked before the await (§3.2), so it cannot be joined
    got = action("await input() then if a then say ok")
    assert got == {"await": ["input"], "@do": [{"if": "a", "@act": "`ok`"}]}
    assert action("if a then await input() then say ok") == {
        "if": "a", "await": ["input"], "@act": "`ok`"}


def test_name_and_description() -> None:
    doc = compile_text('Name "Cake vendor"\nDescription "Algorithm 5"\n')
    assert (doc["name"], doc["description"]) == ("Cake vendor", "Algorithm 5")


def test_stop_and_return() -> None:
    assert action("⊥") == {"@pop": None}
    assert action("null") == {"@pop": None}
    assert action("return") == {"@pop": None}
    assert action("return c * 2") == {"@pop": ["*", "c", 2]}


def test_initialize_values_are_taken_as_written() -> None:
    doc = compile_text('Initialize\n  a <- -3\n  s <- "hi"\n  l <- [1, [true, ⊥]]\n'
                       '  d <- {"k": 2.5}\nend Initialize\n')
    assert doc["fluents"] == {"a": -3, "s": "hi", "l": [1, [True, None]], "d": {"k": 2.5}}
    assert "main" in doc and doc["main"]["@fork"] == []


def test_utility_forms() -> None:
    doc = compile_text("Utility\n  reward 2\nend Utility\n\nUtility (g) reward +1 end Utility\n"
                       "Utility fluent x\n  points [[0, 0], [10, 5.5]]\nend Utility\n")
    assert doc["utility"] == [{"reward": 2}, {"if": "g", "reward": 1},
                              {"fluent": "x", "points": [[0, 0], [10, 5.5]]}]


@pytest.mark.parametrize(("line", "scheme"), [
    ("Plan depth 6", {"depth": 6}),
    ("Plan random", {"random": True}),
    ("Plan mcts iterations 500 depth 8", {"mcts": {"iterations": 500, "depth": 8}}),
])
def test_plan_directive_sets_the_scheme(line: str, scheme: dict[str, Any]) -> None:
    doc = compile_text(f"{line}\nAction\n  x <- 1\nend Action\n")
    assert doc["main"]["scheme"] == scheme


def test_default_depth_and_greedy() -> None:
    assert compile_text("Action\nend Action\n")["main"]["scheme"] == {"depth": DEFAULT_DEPTH}
    assert "scheme" not in compile_text("Plan greedy\n")["main"]


def test_functions_become_components_imported_before_the_actions() -> None:
    doc = compile_text("Function sq(x)\n  return x * x\nend Function\n"
                       "Action\n  y <- sq(3)\nend Action\n")
    assert doc["components"] == {
        "sq": {"@def": ["", "`sq`", "`x`"], "val": {"@pop": ["*", "x", "x"]}}}
    assert doc["main"]["@do"][0] == {"@use": "`sq`", "import": ["", "`sq`"]}
    assert doc["main"]["@do"][1]["@fork"] == [{"@set": "`y`", "val": ["sq", 3]}]


def test_intent_blocks_become_the_nlu_examples() -> None:
    doc = compile_text('Intent statement.flavor.lemon\n  "lemon"\n  "I want lemon"\nend Intent\n'
                       "Intent yes\nend Intent\n")
    assert doc["intents"] == {"statement.flavor.lemon": ["lemon", "I want lemon"], "yes": []}


def test_comments_and_blank_lines_are_ignored() -> None:
    plain = compile_text("Action\n  x <- 1\nend Action\n")
    commented = compile_text("# top\n\nAction   ▷ why\n  x <- 1 # set\n\nend Action # done\n")
    assert plain == commented


# -- errors ----------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "line", "column", "fragment", "offending"), [
    ("Actoin\nend Action\n", 1, 1, "did you mean 'Action'", "Actoin"),
    ("action\n", 1, 1, "did you mean 'Action'", "action"),
    ("Action\n  x <- 1\n", 1, 1, "has no 'end Action'", "Action"),
    ("end Utility\n", 1, 1, "closes no open block", "end"),
    ("Action\n  x <- 1\nend Utility\n", 3, 1, "does not close the open Action", "end"),
    ("Action\n  x <- 1\nAction\nend Action\n", 3, 1, "is 'end Action' missing", "Action"),
    ("Action\n  sey hi\nend Action\n", 2, 3, "did you mean 'say'", "sey"),
    ("Action\n  x <- 1 +\nend Action\n", 2, 11, "expected an expression", ""),
    ("Action\n  x <- (1\nend Action\n", 2, 8, "never closed", "("),
    ('Action\n  say "hello\nend Action\n', 2, 7, "unterminated string", '"hello'),
    ("Action\n  x <- a < b < c\nend Action\n", 2, 14, "do not chain", "<"),
    ("Action\n  x = 1\nend Action\n", 2, 5, "expected '<-'", "="),
    ("Action\n  if a == 1 then\n  x <- 1\nend Action\n", 4, 1, "does not close the open if",
     "end"),
    ("Action\n  else\nend Action\n", 2, 3, "no open 'if", "else"),
    ("Initialize\n  a <- b + 1\nend Initialize\n", 2, 8, "taken as written", "b"),
    ("Initialize\n  a <- 1\nend Initialize\nInitialize\nend Initialize\n", 4, 1, "a second",
     "Initialize"),
    ("Plan depth 0\n", 1, 12, "at least 1", "0"),
    ("Intent yes\n  yes\nend Intent\n", 2, 3, "expected 'end Intent'", "yes"),
    ("Plan fast\n", 1, 6, "unknown plan", "fast"),
    ("Name cake\n", 1, 6, "followed by a \"string\"", "cake"),
    ("Action\n  await input() then\n  x <- 1\nend Action\n", 4, 1,
     "does not close the open await", "end"),
    ("Function f(x)\n  await input() then return 1\nend Function\n", 2, 3, "pure", "await"),
    ("Action a\nend Action\n", 1, 8, "in parentheses", "a"),
    ("Utility (a)\nend Utility\n", 2, 1, "expected 'reward'", "end"),
    ("Action\n  x <- 3 $ 4\nend Action\n", 2, 10, "unexpected character", "$"),
    ("Action\n  x <- a ]\nend Action\n", 2, 10, "closes nothing", "]"),
    ("Initialize\n  a <- 1\nend Initialize\nAction\n  x <- a-b\nend Action\n", 5, 8,
     "read as one name", "a-b"),
    ("Action\n  if input then say hi\nend Action\n", 2, 6, "write input()", "input"),
    ("Function f(x)\n  say x\nend Function\n", 2, 3, "functions are pure", "say"),
    ("Function len(x)\n  return x\nend Function\n", 1, 10, "built-in", "len"),
    ("Function f(x)\n  return x\nend Function\nAction\n  y <- f(1, 2)\nend Action\n", 5, 8,
     "takes 1 argument", "f"),
    ("Action\n  _input <- 1\nend Action\n", 2, 3, "read-only", "_input"),
    ("Action\n  x <- " + "(" * 60 + "1" + ")" * 60 + "\nend Action\n", 2, 58, "nested", "("),
    ("Action\n  " + "if a then " * 60 + "x <- 1\nend Action\n", 2, 503, "nested", "if"),
    ("Action\n  x <- 1" + "0" * 5000 + "\nend Action\n", 2, 8, "number cannot be read", "1000"),
])
def test_errors_carry_line_column_and_text(text: str, line: int, column: int, fragment: str,
                                           offending: str) -> None:
    err = syntax_error(text)
    assert (err.line, err.column) == (line, column), err
    assert fragment in err.message, err
    assert err.text.startswith(offending), err
    assert err.source == "t.dmpl"
    assert str(err).startswith(f"t.dmpl:{line}:{column}: ")


_VOCAB = ["Initialize", "end", "Utility", "Action", "Function", "Plan", "depth", "reward",
          "say", "sense", "if", "then", "else", "return", "<-", "←", "⊥", "_|_", "null",
          "(", ")", "[", "]", "{", "}", ",", ":", "+", "-", "*", "/", "//", "%", "|", "||",
          "and", "or", "not", "==", "<", ">=", "x", "a-b", "question.cake-type", "f", "3",
          "2.5", '"s"', '"', "\n", "\n", "\n", "#", "▷", "true", "fluent", "points", "mcts",
          "iterations", "in"]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(st.text(max_size=200),
                 st.lists(st.sampled_from(_VOCAB), max_size=40).map(" ".join)))
def test_any_text_yields_a_document_or_a_text_syntax_error(text: str) -> None:
    try:
        doc = compile_text(text)
    except TextSyntaxError as err:
        assert err.line >= 1 and err.column >= 1
        return
    assert doc["dmpl"] == "1.0" and "main" in doc


# -- formatter and round trip ------------------------------------------------------------

@pytest.mark.parametrize("name", ["gcd", "lcm", "cake_vendor", "algorithm4"])
def test_examples_round_trip(name: str) -> None:
    doc = compile_text((EXAMPLES / f"{name}.dmpl").read_text(encoding="utf-8"), name)
    text = format_document(doc)
    assert same_json(compile_text(text), doc)
    assert format_document(compile_text(text)) == text


_NAMES = st.sampled_from(["a", "b", "c0", "cake-type", "q.x", "_x", "known_cake-type"])
_LEAF = st.one_of(
    _NAMES,
    st.integers(-10**6, 10**6),
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.booleans(),
    st.none(),
    st.text(max_size=8).map(lambda s: f"`{s}`"),
)
_BINARY = ["-", "/", "//", "%", "==", "!=", "<", "<=", ">", ">=", "|", "in"]
_VARIADIC = ["+", "*", "&&", "||"]


def _extend(children: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    return st.one_of(
        st.tuples(st.sampled_from(_BINARY), children, children).map(list),
        st.tuples(st.sampled_from(_VARIADIC), st.lists(children, min_size=2, max_size=3))
        .map(lambda t: [t[0], *t[1]]),
        st.tuples(st.sampled_from(["!", "-"]), children).map(list),
        st.lists(children, max_size=3).map(lambda items: ["", *items]),
        st.tuples(st.sampled_from(["len", "get", "f"]), st.lists(children, max_size=2))
        .map(lambda t: [t[0], *t[1]]),
    )


_EXPR = st.recursive(_LEAF, _extend, max_leaves=12)


@settings(max_examples=200, deadline=None)
@given(_EXPR, _EXPR)
def test_every_expressible_expression_formats_and_reads_back(cond: Any, value: Any) -> None:
    doc = {"dmpl": "1.0", "utility": [{"if": cond, "reward": value}],
           "main": {"scheme": {"depth": 2},
                    "@fork": [{"@act": value}, {"if": cond, "@set": "`x`", "val": value}]}}
    text = format_document(doc)
    assert same_json(compile_text(text), doc)


def _statement_text(ctx: str) -> st.SearchStrategy[str]:
    def build(inner: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
        lines = st.lists(inner, max_size=2).map("\n".join)
        return st.one_of(
            st.builds(lambda c, s: f"if {c} then {s}", st.sampled_from(["a", "not b", "null"]),
                      inner),
            st.builds(lambda c, b: f"if {c} then\n{b}\nend if", st.sampled_from(["a", "1"]),
                      lines),
            st.builds(lambda b, c, o: f"if a then\n{b}\nelse if {c} then\n{o}\nelse\n{b}\nend if",
                      lines, st.sampled_from(["b", "null"]), lines),
            *([st.builds(lambda s: f"await input(\"go\") then {s}", inner),
               st.builds(lambda b: f"await a then\n{b}\nend await", lines)]
              if ctx == "action" else []),
        )

    simple = [
        st.builds(lambda n, v: f"{n} <- {v}", _NAMES, st.sampled_from(["1", "a + b", '"s"'])),
        st.just("return a"),
        st.just("return null"),
    ]
    if ctx == "action":
        simple += [
            st.builds(lambda w: f"say {w}", st.sampled_from(["hi", '"hello you"', "(a)", "a * 2"])),
            st.builds(lambda n: f"sense {n}", _NAMES),
            st.just("⊥"),
        ]
        simple.append(st.builds(lambda s: f"await input() then {s}", st.one_of(*simple)))
    return st.recursive(st.one_of(*simple), build, max_leaves=4)


_ACTION_TEXT = st.builds(
    lambda cond, body: (f"Action ({cond})" if cond else "Action") + "\n" + "\n".join(body)
    + "\nend Action",
    st.sampled_from(["", "a", "greeted and not b", "null"]),
    st.lists(_statement_text("action"), max_size=3))
_OTHER_BLOCKS = st.lists(st.one_of(
    st.builds(lambda v: f"Initialize\n  a <- {v}\n  b <- [1, \"x\"]\nend Initialize",
              st.sampled_from(["1", "-2.5", "null", '{"k": true}'])),
    st.builds(lambda c, r: f"Utility{c}\n  reward {r}\nend Utility",
              st.sampled_from(["", " (a)", " (null)", " (x | y and not z)"]),
              st.sampled_from(["1", "+c", "1 / c", "f(a, b)"])),
    st.just("Utility fluent a\n  points [[0, 1], [2.5, -1]]\nend Utility"),
    st.just('Intent answer.yes\n  "yes"\n  "yup \\"sure\\""\nend Intent'),
    st.just('Name "a \\"policy\\""\nDescription "üñí"'),
    st.builds(lambda n, body: f"Function {n}(p, q)\n" + "\n".join(body) + "\nend Function",
              st.sampled_from(["f", "g"]), st.lists(_statement_text("function"), max_size=3)),
), max_size=3, unique_by=lambda b: b.split("\n")[0].split("(")[0])


@settings(max_examples=100, deadline=None)
@given(_OTHER_BLOCKS, st.lists(_ACTION_TEXT, max_size=3),
       st.sampled_from(["", "Plan depth 2\n", "Plan greedy\n"]))
def test_text_round_trip_is_stable(blocks: list[str], actions: list[str], plan: str) -> None:
    text = plan + "\n".join(blocks + actions) + "\n"
    doc = compile_text(text)
    formatted = format_document(doc)
    assert same_json(compile_text(formatted), doc)
    assert format_document(compile_text(formatted)) == formatted


@pytest.mark.parametrize(("doc", "pointer", "fragment"), [
    ({"@act": "`hi`"}, "", "policy documents"),
    ({"dmpl": "1.0", "preferences": [], "main": {"@fork": []}}, "", "'preferences'"),
    ({"dmpl": "1.0", "name": 3, "main": {"@fork": []}}, "/name", "string"),
    ({"dmpl": "1.0", "main": {"@fork": [{"once": True, "@act": 1}]}}, "/main/@fork/0",
     "(once)"),
    ({"dmpl": "1.0", "main": {"@act": "`hi`"}}, "/main", "root @fork"),
    ({"dmpl": "1.0", "main": {"@fork": [{"@run": "`C`"}]}}, "/main/@fork/0", "@run"),
    ({"dmpl": "1.0", "main": {"@fork": [{"@act": {"`k`": 1}}]}}, "/main/@fork/0/@act",
     "dictionary"),
    ({"dmpl": "1.0", "main": {"@fork": [{"@act": ["+", "a"]}]}}, "/main/@fork/0/@act",
     "1 argument"),
    ({"dmpl": "1.0", "main": {"@fork": [{"@act": "two words"}]}}, "/main/@fork/0/@act",
     "cannot be written as a name"),
    ({"dmpl": "1.0", "main": {"scheme": {"depth": 0}, "@fork": []}}, "/main/scheme",
     "Plan line"),
    ({"dmpl": "1.0", "main": {"@fork": [{"id": "x", "@act": 1}]}}, "/main/@fork/0", ""),
    ({"dmpl": "1.0", "main": {"@fork": [{"@do": [{"@act": 1}]}]}}, "/main/@fork/0",
     "reads back as a different document"),
])
def test_documents_that_do_not_fit_are_refused_with_a_pointer(doc: Any, pointer: str,
                                                               fragment: str) -> None:
    with pytest.raises(ValidationError) as info:
        format_document(doc)
    issue = info.value.issues[0]
    assert issue.pointer == pointer, issue
    assert issue.code == "not_text_syntax"
    assert fragment in issue.message, issue


def test_formatter_writes_what_the_compiler_reads() -> None:
    doc = {"dmpl": "1.0", "fluents": {"g": False},
           "main": {"scheme": {"depth": 1},
                    "@fork": [{"if": ["!", "g"], "@do": [{"@act": "`hi`"},
                                                           {"@act": "name"},
                                                           {"@set": "`g`", "val": True}]}]}}
    assert format_document(doc) == (
        "Plan depth 1\n\nInitialize\n  g <- false\nend Initialize\n\n"
        "Action (not g)\n  say hi\n  say (name)\n  g <- true\nend Action\n")


# -- the examples run ------------------------------------------------------------------

def test_algorithm2_compiles_to_the_conformance_gcd_program() -> None:
    doc = compile_text((EXAMPLES / "gcd.dmpl").read_text(encoding="utf-8"))
    divides = [["|", "c", "a0"], ["|", "c", "b0"]]
    assert same_json(doc, {
        "dmpl": "1.0",
        "fluents": {"a0": 8, "b0": 12, "a": 8, "b": 12, "c": None},
        "utility": [{"if": divides[0], "reward": 1}, {"if": divides[1], "reward": 1},
                    {"if": ["&&", *divides], "reward": "c"}],
        "main": {"scheme": {"depth": 3}, "@fork": [
            {"@set": "`a`", "val": ["+", "a", "b"]}, {"@set": "`b`", "val": ["+", "b", "a"]},
            {"@set": "`a`", "val": ["-", "a", "b"]}, {"@set": "`b`", "val": ["-", "b", "a"]},
            {"@do": [{"@set": "`c`", "val": "a"}, {"@pop": "c"}]}]},
    })


def _session(name: str) -> Any:
    runtime = pytest.importorskip("dmpl_core")
    if not hasattr(runtime, "Session"):
        pytest.skip("the interpreter is not available yet")
    doc = compile_text((EXAMPLES / f"{name}.dmpl").read_text(encoding="utf-8"), name)
    return runtime.Session(runtime.load_program(doc), seed=0)


@pytest.mark.parametrize(("name", "result"), [("gcd", 4), ("lcm", 24)])
def test_gcd_and_lcm_end_with_their_results(name: str, result: int) -> None:
    turn = _session(name).start()
    assert turn.status == "ended"
    assert turn.events[-1] == {"type": "end", "result": result}


def test_cake_vendor_holds_its_dialogue() -> None:
    session = _session("cake_vendor")

    def acts(turn: Any) -> list[Any]:
        return [e["payload"] for e in turn.events if e["type"] == "act"]

    turn = session.start()
    assert (acts(turn), turn.status) == (["greeting", "question.cake-type"], "suspended")
    turn = session.input(text="sponge")
    assert (acts(turn), turn.status) == (["question.cake-flavors"], "suspended")
    assert session.variables["cake-type"] == "sponge"
    turn = session.input(text="chocolate", intent="flavor.chocolate")
    assert (acts(turn), turn.status) == ([], "idle")
    assert session.variables["flavor"] == "flavor.chocolate"  # the intent wins over the text
    assert session.variables["known_cake_flavor"] is True


def test_sense_stores_the_intent_the_nlu_found() -> None:
    runtime = pytest.importorskip("dmpl_core")
    if not hasattr(runtime, "Session"):
        pytest.skip("the interpreter is not available yet")
    doc = compile_text('Intent answer.yes\n  "yes"\n  "yes please"\nend Intent\n'
                       "Initialize\n  asked <- false\nend Initialize\n"
                       "Utility (asked) reward 1 end Utility\n"
                       "Action (not asked)\n  say question\n  sense reply\n  asked <- true\n"
                       "end Action\n")
    session = runtime.Session(runtime.load_program(doc), seed=0)
    assert session.start().status == "suspended"
    session.input(text="yes please")
    assert session.variables["reply"] == "answer.yes"


def test_algorithm4_folds_to_the_goal_with_external_functions() -> None:
    session = _session("algorithm4")
    turn = session.start()
    assert turn.status == "idle"
    assert session.variables["keypoints"] == [20, 40]


# -- the CLI -----------------------------------------------------------------------------

def _cli(*argv: str) -> int:
    from dmpl_core.cli import compile as command

    parser = argparse.ArgumentParser(prog="dmpl")
    command.register(parser.add_subparsers())
    args = parser.parse_args(list(argv))
    return int(args.func(args))


def test_cli_compiles_to_json_and_back(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    out = tmp_path / "gcd.json"
    assert _cli("compile", str(EXAMPLES / "gcd.dmpl"), "-o", str(out)) == 0
    doc = json.loads(out.read_text(encoding="utf-8"))
    assert doc["main"]["scheme"] == {"depth": 3}
    # It says what it wrote, as `dmpl synth` does (stderr; stdout is empty with -o).
    said = capsys.readouterr()
    assert said.out == ""
    assert said.err == (f"wrote {out}: a policy document, {len(doc['fluents'])} fluents, "
                        f"{len(doc['utility'])} utility rule{'s' if len(doc['utility']) > 1 else ''}"
                        f" from {EXAMPLES / 'gcd.dmpl'}\n")
    text_out = tmp_path / "gcd.dmpl"
    assert _cli("compile", "--to-text", str(out), "-o", str(text_out)) == 0
    written = text_out.read_text(encoding="utf-8")
    assert capsys.readouterr().err == (f"wrote {text_out}: {written.count(chr(10))} lines of "
                                       f"text syntax from {out}\n")
    assert same_json(compile_text(written), doc)


def test_cli_reports_file_line_column(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                      ) -> None:
    bad = tmp_path / "bad.dmpl"
    bad.write_text("Action\n  x <- 1\n", encoding="utf-8")
    assert _cli("compile", str(bad)) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"{bad}:1:1: Action opened at line 1 has no 'end Action'")
    assert _cli("compile", str(tmp_path / "missing.dmpl")) == 1
    assert "cannot read" in capsys.readouterr().err
