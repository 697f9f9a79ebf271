"""DMS (the W3C Dialogue Manager Script): compiler, errors, components, formatter, CLI, examples."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dmpl_core import TextSyntaxError, load_program
from dmpl_core.cli import main as dmpl_main
from dmpl_core.dms import DoesNotFit, compile_dms, compile_dms_file, format_dms
from dmpl_core.session import Session

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


def main_of(text: str) -> Any:
    return compile_dms(text)["main"]


def chat(doc: Any, *inputs: str) -> list[list[Any]]:
    s = Session(load_program(doc), seed=0)
    out = [s.start().acts]
    out += [s.input(text=t).acts for t in inputs]
    return out


# -- the language ----------------------------------------------------------------------------


def test_statements_compile_as_the_report_writes_them() -> None:
    assert main_of('act "hi"\nx = 1\npop x') == {"@do": [
        {"@act": "`hi`"}, {"@set": "`x`", "val": 1}, {"@pop": "x"}]}
    assert main_of("once { a, b = [1, 2] }") == {"@do": [
        {"@do": [{"@set": ["", "`a`", "`b`"], "val": ["", 1, 2]}], "once": True}]}
    assert main_of("d[\"k\"][0] = 5") == {"@do": [
        {"@set": "`d`", "val": ["edit", "d", 5, "`k`", 0]}]}
    assert main_of('use "math" import _') == {"@do": [{"@use": "`math`", "import": ["", "`_`"]}]}
    assert main_of("def f(a, b) { pop a }") == {"@do": [
        {"@def": ["", "`f`", "`a`", "`b`"], "val": {"@do": [{"@pop": "a"}]}}]}
    assert main_of("hop 2") == {"@do": [{"@hop": 2}]}


def test_if_else_and_fork_and_schemes() -> None:
    assert main_of("if x { act 1 } else if y { act 2 } else { act 3 }") == {"@do": [{"@fork": [
        {"@do": [{"@act": 1}], "if": "x"}, {"@do": [{"@act": 2}], "if": "y"},
        {"@do": [{"@act": 3}]}]}]}
    assert main_of("#{depth: 1, model: [[{x: 0}, {x: 10}]]}\nfork { _ { x = 1 } }") == {"@do": [
        {"@fork": [{"@do": [{"@set": "`x`", "val": 1}]}],
         "scheme": {"`depth`": 1, "`model`": ["", ["", {"`x`": 0}, {"`x`": 10}]]}}]}


def test_input_and_run_bind_their_variable_as_the_w3c_compiler_does() -> None:
    assert main_of("input -> a { a == \"y\" { act a } _ { act 0 } }") == {"@do": [{"@fork": [
        {"@do": [{"@act": "_nlu"}], "if": ["==", "_nlu", "`y`"]}, {"@do": [{"@act": 0}]}],
        "await": ["input"]}]}
    assert main_of('run "c" (1) -> r { r { act r } }') == {"@do": [{"@do": [
        {"@run": "`c`", "args": ["", 1]},
        {"@fork": [{"@do": [{"@act": "_return"}], "if": "_return"}], "await": ["return"]}]}]}
    assert main_of('run "c" () -> r') == {"@do": [{"@do": [
        {"@run": "`c`", "args": [""]},
        {"@fork": [{"@do": [{"@set": "`r`", "val": "_return"}]}], "await": ["return"]}]}]}


def test_precedence_is_the_w3c_compilers() -> None:
    # Loosest first: && then || (so a || b && c is (a || b) && c), is, in, comparisons,
    # ++ + - %, * /, then !.
    assert main_of("x = a || b && c")["@do"][0]["val"] == ["&&", ["||", "a", "b"], "c"]
    assert main_of("x = 1 + 2 * 3 - 4")["@do"][0]["val"] == ["-", ["+", 1, ["*", 2, 3]], 4]
    assert main_of("x = a is b")["@do"][0]["val"] == ["==", "a", "b"]
    assert main_of("x = !a == b")["@do"][0]["val"] == ["==", ["!", "a"], "b"]
    assert main_of("x = f(1)[0] - -2")["@do"][0]["val"] == ["-", ["get", 0, ["f", 1]], -2]
    assert main_of('x = exists("y")')["@do"][0]["val"] == ["?", "`y`"]
    assert main_of("x = 2.0 + 2.5")["@do"][0]["val"] == ["+", 2, 2.5]


def test_a_call_needs_its_parenthesis_right_after_the_name() -> None:
    # As in the W3C grammar, f (x) is not a call: the next statement cannot start with "(".
    with pytest.raises(TextSyntaxError, match="expected a statement") as e:
        compile_dms("x = f\n(1)")
    assert (e.value.line, e.value.column, e.value.text) == (2, 1, "(")


@pytest.mark.parametrize(("text", "line", "column", "near", "says"), [
    ("act", 1, 4, "", "expected a value"),
    ('act "open', 1, 5, '"open', "closing quote"),
    ("fork {\n  if x { act 1 }\n}", 2, 3, "if", "do not need an 'if'"),
    ("x = (1 +\n", 2, 1, "", "expected a value"),
    ("once {\n  act 1\n", 3, 1, "", "no closing '}'"),
    ("greet()", 1, 1, "greet", "a call is not a statement"),
    ("act 1.2.3", 1, 5, "1.2.3", "not a number"),
    ("#{depth: 1}\nact 1", 1, 1, "#", "right before 'fork' or 'if'"),
    ("_nlu = 1", 1, 1, "_nlu", "set by the runtime"),
    ("x = {a: 1, a: 2}", 1, 12, "a", "appears twice"),
    ("act @", 1, 5, "@", "unexpected character"),
    ("} else { act 1 }", 1, 1, "}", "expected a statement"),
])
def test_errors_say_where_and_why(text: str, line: int, column: int, near: str,
                                  says: str) -> None:
    with pytest.raises(TextSyntaxError) as e:
        compile_dms(text, "bot.dms")
    err = e.value
    assert (err.line, err.column, err.text) == (line, column, near), str(err)
    assert says in err.message and err.source == "bot.dms"


def test_deep_nesting_is_an_error_not_a_crash() -> None:
    with pytest.raises(TextSyntaxError, match="nested too deeply"):
        compile_dms("x = " + "[" * 500 + "]" * 500)


# -- components ------------------------------------------------------------------------------


def test_components_come_from_files_beside_the_script(tmp_path: Path) -> None:
    (tmp_path / "main.dms").write_text('once { use "math" import _ }\n'
                                       'run "greet" ("Ann") -> r { _ { act r } }\n'
                                       'act square(3)\ninput -> x { _ { pop x } }\n')
    (tmp_path / "math.dms").write_text("once { def square(n) { pop n * n } }\n")
    (tmp_path / "greet.dms").write_text('pop "hi " + _args[0]\n')
    doc = compile_dms_file(tmp_path / "main.dms")
    assert set(doc["components"]) == {"math", "greet"}
    assert chat(doc, "bye") == [["hi Ann", 9], []]


def test_component_blocks_keep_a_document_in_one_file() -> None:
    doc = compile_dms('component "lib" { once { k = 2 } }\nonce { use "lib" import k }\n'
                      "act k\ninput -> x { _ { pop true } }")
    assert doc["components"] == {"lib": {"@do": [{"@do": [{"@set": "`k`", "val": 2}],
                                                  "once": True}]}}
    assert chat(doc) == [[2]]
    with pytest.raises(TextSyntaxError, match="defined twice"):
        compile_dms('component "a" { act 1 }\ncomponent "a" { act 2 }')


def test_a_missing_component_is_the_validators_error_with_its_pointer() -> None:
    from dmpl_core import ValidationError

    with pytest.raises(ValidationError) as e:
        load_program(compile_dms('run "nowhere" ()'))
    assert e.value.issues[0].pointer == "/main/@do/0/@do/0/@run"


# -- the formatter ---------------------------------------------------------------------------


ROUND_TRIPS = [
    'act "hi"\nx = 1 + 2 * 3\nact x',
    "once {\n  n = 0\n}\nif n > 2 {\n  pop n\n} else {\n  n = n + 1\n}",
    "#{depth: 2, model: [[{x: 0}, {x: 1}]]}\nfork {\n  _ {\n    x = x - 1\n  }\n}",
    'input -> response {\n  response == "yes" {\n    act "ok"\n  }\n  _ {\n    hop 1\n  }\n}',
    'run "c" (1, [2]) -> result {\n  result {\n    act result\n  }\n}\n\ncomponent "c" {\n'
    "  pop _args[0]\n}",
    "def f(a) {\n  pop a[0] - (1 - 2)\n}\nx = (a || b) && !c\nd = {key: f([1]), \"two words\": "
    "null}",
    'await input() {\n  if input("yes") {\n    act "ok"\n  }\n}',
    '// Greets.\n//\n// Twice.\nact "hi"\nfork {\n  // the first\n  x > 1 {\n    act 1\n  }\n'
    '  _ {\n    // inner\n    act 2\n  }\n}',
]


def test_comments_on_their_own_lines_are_notes() -> None:
    doc = compile_dms('// says hi\nact "hi" // not this one\nfork {\n  // yes\n  x { act 1 }\n}')
    assert doc["main"]["@do"][0] == {"@act": "`hi`", "note": "says hi"}
    assert doc["main"]["@do"][1]["@fork"][0]["note"] == "yes"
    assert "note" not in doc["main"]["@do"][1]  # the trailing comment belongs to no statement


@pytest.mark.parametrize("text", ROUND_TRIPS)
def test_formatting_round_trips(text: str) -> None:
    doc = compile_dms(text)
    formatted = format_dms(doc)
    assert formatted == text + "\n"
    assert compile_dms(formatted) == doc


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.dms")), ids=lambda p: p.stem)
def test_examples_round_trip(path: Path) -> None:
    doc = compile_dms_file(path)
    once = format_dms(doc)
    assert format_dms(compile_dms(once)) == once
    assert compile_dms(once) == compile_dms(format_dms(compile_dms(once)))


def test_plain_schemes_keep_their_idle_default_in_dms() -> None:
    doc = {"@fork": [{"@act": "`a`"}], "scheme": {"depth": 2}}
    text = format_dms(doc)
    assert text.startswith("#{depth: 2, idle: true}")
    assert load_program(compile_dms(text)).stmt_at("/main/@do/0").idle is True


def test_floats_that_look_whole_stay_floats() -> None:
    doc = {"@act": ["to_str", 2.0]}
    text = format_dms(doc)
    assert chat(compile_dms(text))[0][:1] == chat(doc)[0][:1] == ["2.0"]


@pytest.mark.parametrize(("doc", "pointer"), [
    ({"dmpl": "1.0", "main": {"@act": 1}, "utility": []}, "/utility"),
    ({"@act": 1, "id": "x"}, ""),
    ({"@act": 1, "note": 3}, "/note"),
    ({"@do": [{"@act": ["//", 4, 2]}]}, "/@do/0/@act/0"),
    ({"@fork": [{"once": True, "@act": 1}]}, "/@fork/0/once"),
    ({"@act": {"k": 1}}, "/@act"),
    ({"@act": "cake-type"}, "/@act"),
])
def test_what_does_not_fit_says_where(doc: Any, pointer: str) -> None:
    with pytest.raises(DoesNotFit) as e:
        format_dms(doc)
    assert e.value.pointer == pointer


# -- the CLI ---------------------------------------------------------------------------------


def test_cli_compiles_and_formats_dms(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "bot.dms"
    src.write_text('act "hello"\ninput -> x { _ { pop x } }\n')
    assert dmpl_main(["compile", str(src)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["main"]["@do"][0] == {"@act": "`hello`"}
    js = tmp_path / "bot.json"
    js.write_text(json.dumps(doc))
    assert dmpl_main(["compile", str(js), "--to-dms"]) == 0
    assert capsys.readouterr().out.startswith('act "hello"\ninput -> response {')
    src.write_text("act (1\n")
    assert dmpl_main(["compile", str(src)]) == 1
    assert f"{src}:2:1: expected ')'" in capsys.readouterr().err
    js.write_text(json.dumps({"@act": ["//", 1, 2]}))
    assert dmpl_main(["compile", str(js), "--to-dms"]) == 1
    assert "#/@act/0: this document does not fit DMS" in capsys.readouterr().err


def test_cli_validate_reports_dms_errors_with_line_and_column(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "bad.dms"
    src.write_text("fork {\n  if x { act 1 }\n}\n")
    assert dmpl_main(["validate", str(src)]) == 1
    assert f"{src}:2:3:" in capsys.readouterr().out


# -- the examples ----------------------------------------------------------------------------


def test_guessing_game(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    doc = compile_dms_file(EXAMPLES / "guessing_game.dms")
    s = Session(load_program(doc), seed=3)
    assert s.start().acts == ["Guess the number!", "Please input your guess."]
    low, high = 1, 100
    for _ in range(8):  # bisection finds it within 7 guesses
        guess = (low + high) // 2
        acts = s.input(text=str(guess)).acts
        if acts == ["You win!"]:
            break
        assert acts in (["Too big!", "Please input your guess."],
                        ["Too small!", "Please input your guess."])
        if acts[0] == "Too big!":
            high = guess - 1
        else:
            low = guess + 1
    assert s.status == "ended" and s.variables["secret_number"] == guess
    monkeypatch.setattr("sys.stdin", io.StringIO("50\n/quit\n"))
    assert dmpl_main(["chat", str(EXAMPLES / "guessing_game.dms")]) == 0
    assert "Guess the number!" in capsys.readouterr().out


def test_cake_vendor_in_dms_plans_its_questions_and_takes_the_order() -> None:
    doc = compile_dms_file(EXAMPLES / "cake_vendor.dms")
    assert chat(doc, "pie", "layer", "lemon", "yes") == [
        ["Hello! Welcome to the bakery.",
         "What kind of cake would you like: sponge, cheesecake or layer cake?"],
        ["Sorry, we only bake sponge, cheesecake or layer cakes.",
         "What kind of cake would you like: sponge, cheesecake or layer cake?"],
        ["Which flavor? We have chocolate or vanilla."],
        ["Do you have any cavities or diabetes?"],
        ["Then we will bake it with Xylitol instead of sugar.",
         "One lemon layer baked with Xylitol, coming right up. Goodbye!"]]
    s = Session(load_program(doc))
    s.start()
    for text in ("sponge", "amaretto", "no"):
        s.input(text=text)
    assert s.status == "ended"
    assert s.result == {"type": "sponge", "flavor": "amaretto", "sugarless": False}


def test_dms_examples_are_bundled() -> None:
    from dmpl_core.examples import EXAMPLES_DIR

    for name in ("guessing_game.dms", "cake_vendor.dms"):
        assert (EXAMPLES / name).read_bytes() == (EXAMPLES_DIR / name).read_bytes()


# -- properties ------------------------------------------------------------------------------

_VOCAB = ["act", "once", "if", "else", "fork", "input", "->", "run", "use", "import", "def",
          "pop", "hop", "await", "component", "_", "{", "}", "(", ")", "[", "]", ",", ":", "=",
          "#", "+", "-", "*", "/", "%", "++", "==", "!=", "<", ">=", "&&", "||", "!", "in", "is",
          "x", "y", "f", "1", "2.5", '"s"', '"', "true", "null", "\n", "//", "\\"]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(st.text(max_size=200),
                 st.lists(st.sampled_from(_VOCAB), max_size=40).map(" ".join)))
def test_any_text_yields_a_document_or_a_dms_syntax_error(text: str) -> None:
    try:
        doc = compile_dms(text)
    except TextSyntaxError as err:
        assert err.line >= 1 and err.column >= 1
        return
    assert doc["dmpl"] == "1.0" and "main" in doc
    # Whatever compiles formats, and the text compiles back to the same document.
    try:
        formatted = format_dms(doc)
    except DoesNotFit:
        return
    assert compile_dms(formatted) == compile_dms(format_dms(compile_dms(formatted)))


@pytest.mark.parametrize("text", ["act 1e400", "act " + "9" * 5000])
def test_numbers_too_large_are_syntax_errors(text: str) -> None:
    with pytest.raises(TextSyntaxError, match="too large") as e:
        compile_dms(text)
    assert (e.value.line, e.value.column) == (1, 5)
