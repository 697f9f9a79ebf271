"""The bundled example policies: each one validates, runs in `dmpl chat`, and behaves as described."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import pytest

from dmpl_core import DmplError, Program, Session, Turn, load_program, validate
from dmpl_core.cli import main as dmpl_main
from dmpl_core.examples import EXAMPLES_DIR, example_names, example_path

REPO_EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NAMES = ["cake_vendor", "gcd", "interruptions", "lcm", "planet_trivia"]

_programs: dict[str, Program] = {}


def program(name: str) -> Program:
    if name not in _programs:
        _programs[name] = load_program(json.loads(example_path(name).read_text(encoding="utf-8")))
    return _programs[name]


def acts(turn: Turn) -> list[Any]:
    return [e["payload"] for e in turn.events if e["type"] == "act"]


def problems(turn: Turn) -> list[dict[str, Any]]:
    return [e for e in turn.events if e["type"] in ("error", "diagnostic")]


def result(turn: Turn) -> Any:
    [end] = [e for e in turn.events if e["type"] == "end"]
    return end["result"]


class Chat:
    """A session of one example, driven by text the way a person would type it."""

    def __init__(self, name: str) -> None:
        self.session = Session(program(name), seed=0)
        self.first = self.session.start()
        assert problems(self.first) == []

    def say(self, text: str) -> Turn:
        turn = self.session.input(text=text)
        assert problems(turn) == [], turn.events
        return turn

    def var(self, name: str) -> Any:
        return self.session.variables[name]


# --- the collection ---------------------------------------------------------------------------

def test_bundled_examples_are_listed() -> None:
    assert example_names() == NAMES
    assert example_path("gcd") == example_path("gcd.json") == EXAMPLES_DIR / "gcd.json"


@pytest.mark.parametrize("bad", ["nope", "", "../gcd", "gcd/../../x"])
def test_unknown_example_names_the_ones_there_are(bad: str) -> None:
    with pytest.raises(DmplError, match="cake_vendor, gcd"):
        example_path(bad)


@pytest.mark.parametrize("name", NAMES)
def test_example_is_a_clean_policy_document(name: str) -> None:
    doc = json.loads(example_path(name).read_text(encoding="utf-8"))
    report = validate(doc)
    assert report.errors == [] and report.warnings == []
    assert doc["dmpl"] == "1.0" and doc["name"] and doc["description"]


@pytest.mark.parametrize("name", NAMES)
def test_repository_examples_folder_holds_the_same_files(name: str) -> None:
    linked = REPO_EXAMPLES / f"{name}.json"
    assert linked.read_bytes() == example_path(name).read_bytes()


@pytest.mark.parametrize(("name", "typed", "expected"), [
    ("cake_vendor", "a cake\n/quit\n", "Do you have any cavities?"),
    ("interruptions", "I want to quit\n", "bye"),
    ("planet_trivia", "jupiter\n", "Exactly!"),
    ("gcd", "", "ended with 4"),
])
def test_runs_in_dmpl_chat(name: str, typed: str, expected: str, monkeypatch: pytest.MonkeyPatch,
                           capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO(typed))
    assert dmpl_main(["chat", str(REPO_EXAMPLES / f"{name}.json")]) == 0
    assert expected in capsys.readouterr().out


# --- GCD and LCM (dissertation, Algorithms 2 and 3) -------------------------------------------

def test_gcd_finds_4() -> None:
    turn = Session(program("gcd"), seed=0).start()
    assert turn.status == "ended" and acts(turn) == [] and problems(turn) == []
    assert result(turn) == 4


def test_lcm_finds_24() -> None:
    session = Session(program("lcm"), seed=0)
    turn = session.start()
    assert turn.status == "ended" and problems(turn) == []
    assert result(turn) == 24 and session.variables["c"] == 24


# --- planet trivia (W3C) -------------------------------------------------------------------

QUESTION = "What's the biggest planet?"


def test_trivia_right_answer_in_free_text() -> None:
    chat = Chat("planet_trivia")
    assert acts(chat.first) == [QUESTION] and chat.first.status == "suspended"
    turn = chat.say("is it Jupiter?")
    assert acts(turn) == ["Exactly!", "Thanks for playing!"]
    assert turn.status == "ended" and result(turn) == 0
    assert chat.var("Is-Answer-Given") is True


def test_trivia_wrong_answers_earn_hints_then_the_answer() -> None:
    chat = Chat("planet_trivia")
    turn = chat.say("Saturn?")
    assert acts(turn) == ["Nope. That's not the biggest.", "Here's a hint:", "It has a big red spot.",
                          QUESTION]
    turn = chat.say("the sun")
    assert acts(turn) == ["That's not a planet.", "Here's a hint:",
                          "Its name begins with the letter J.", QUESTION]
    assert chat.var("Wrong-Counter") == 2 and chat.var("Is-Hint2-Given") is True
    turn = chat.say("no idea")
    assert acts(turn) == ["Hmm, that's not it.", "The biggest planet is Jupiter.", "Thanks for playing!"]
    assert turn.status == "ended" and result(turn) == 3


def test_trivia_typo_after_a_hint_still_counts() -> None:
    chat = Chat("planet_trivia")
    chat.say("mars")
    turn = chat.say("jupitr")
    assert acts(turn)[0] == "Exactly!" and result(turn) == 1
    assert chat.var("Is-Hint1-Given") is True and chat.var("Is-Hint2-Given") is False


def test_trivia_intent_sent_by_a_client() -> None:
    chat = Chat("planet_trivia")
    turn = chat.session.input(intent="planet.jupiter")
    assert acts(turn)[0] == "Exactly!"


# --- interruptions (W3C) -------------------------------------------------------------------

COLOR = "What's your favorite color?"


def test_interruption_answers_loop_back_to_the_question() -> None:
    chat = Chat("interruptions")
    assert acts(chat.first) == [COLOR]
    assert acts(chat.say("red")) == ["That's my favorite color, too!", COLOR]
    assert acts(chat.say("I like blue")) == ["I've never heard of it", COLOR]
    assert chat.session.status == "suspended"


def test_interruption_help_preempts_the_waiting_question() -> None:
    chat = Chat("interruptions")
    turn = chat.say("help me")
    assert acts(turn)[0].startswith("I'd just like to know your favorite color.")
    assert acts(turn)[1:] == [COLOR]  # the answer was not judged: the handler took the input
    assert any(t["type"] == "replan" for t in turn.trace)


def test_interruption_quit_preempts_and_ends() -> None:
    chat = Chat("interruptions")
    chat.say("green")
    turn = chat.say("I want to quit")
    assert acts(turn) == ["bye"] and turn.status == "ended" and result(turn) == "quit"


# --- cake vendor (dissertation, Algorithm 5 and appendix C) --------------------------------

GREETING = ["Hi there! Welcome to our bakery.", "What can I get for you today?"]
KIND = "Which kind of cake would you like? We have sponge cakes, cheesecakes and layer cakes."


def test_cake_vendor_reference_dialogue_from_raw_text() -> None:
    """Appendix C / cake-01: diabetic, accepts Xylitol, answers the type question with a flavor."""
    chat = Chat("cake_vendor")
    assert acts(chat.first) == GREETING and chat.first.status == "suspended"
    assert acts(chat.say("I'd like a cake")) == ["Sure.", "Do you have any cavities?"]
    assert acts(chat.say("nope")) == ["And are you diabetic?"]
    assert acts(chat.say("yes, I am")) == [
        "Then we'll bake your cake with Xylitol instead of sugar.", "Would that be alright?"]
    assert acts(chat.say("sure, that's fine")) == [KIND]
    assert acts(chat.say("lemon, I think")) == [
        "I'm afraid lemon isn't available for our sponge cakes.",
        "Our sponge cakes come in chocolate or amaretto.", "Which flavor would you prefer?"]
    turn = chat.say("chocolate then")
    assert acts(turn) == ["Here you go, your chocolate sponge cake is ready!",
                          "As promised, it's sweetened with Xylitol.", "Goodbye, and enjoy!"]
    assert turn.status == "ended"
    assert result(turn) == {"product": "cake", "type": "sponge", "flavor": "chocolate",
                            "sugarless": True}
    assert chat.var("cavities") is False and chat.var("diabetic") is True


def test_cake_vendor_flavor_question_lists_the_options() -> None:
    """cake-03: a layer cake; the customer asks which flavors there are."""
    chat = Chat("cake_vendor")
    chat.say("I'm looking for a cake for my sister's birthday")
    chat.say("no")
    assert acts(chat.say("not at all")) == [KIND]
    assert acts(chat.say("a layer cake")) == ["Which flavor would you prefer?"]
    assert acts(chat.say("What flavors do you have?")) == [
        "Our layer cakes come in chocolate, vanilla or lemon.", "Which flavor would you prefer?"]
    turn = chat.say("Vanilla, she loves vanilla.")
    assert acts(turn)[0] == "Here you go, your vanilla layer cake is ready!"
    assert result(turn)["flavor"] == "vanilla"


@pytest.mark.parametrize(("said", "expected_acts", "expected"), [
    # cake-05, held out: everything volunteered at once, so only the health questions remain
    (["Could I get an amaretto sponge cake?", "No.", "Nope."],
     [["Sure.", "Do you have any cavities?"], ["And are you diabetic?"],
      ["Here's your amaretto sponge cake"]],
     {"product": "cake", "type": "sponge", "flavor": "amaretto", "sugarless": False}),
    # cake-06, held out: refuses Xylitol
    (["I want a cake.", "Yes, a few.", "I am, yes.", "No, I really want a cake made with proper sugar."],
     [["Sure.", "Do you have any cavities?"], ["And are you diabetic?"],
      ["Then we'll bake your cake with Xylitol instead of sugar.", "Would that be alright?"],
      ["I'm sorry, but we can't bake your cake with sugar.", "Goodbye, take care!"]],
     None),
    # cake-07, held out: leaves at the type question
    (["cake, I guess", "no", "no", "Hmm, actually I'll pass. No thanks, bye."],
     [["Sure.", "Do you have any cavities?"], ["And are you diabetic?"], [KIND],
      ["Okay, goodbye! Come back any time."]],
     None),
])
def test_cake_vendor_held_out_transcripts(said: list[str], expected_acts: list[list[str]],
                                          expected: Any) -> None:
    chat = Chat("cake_vendor")
    for text, want in zip(said, expected_acts, strict=True):
        turn = chat.say(text)
        got = acts(turn)
        if want == ["Here's your amaretto sponge cake"]:
            assert got[0] == "Here you go, your amaretto sponge cake is ready!"
        else:
            assert got == want, (text, got)
    assert turn.status == "ended" and result(turn) == expected


def test_cake_vendor_cookies_skip_the_health_questions() -> None:
    chat = Chat("cake_vendor")
    assert acts(chat.say("some cookies, please")) == ["Sure.", "Which flavor would you prefer?"]
    turn = chat.say("amaretto")
    assert acts(turn)[0] == "Here you go, your amaretto cookies are ready!"
    assert result(turn) == {"product": "cookies", "type": "cookies", "flavor": "amaretto",
                            "sugarless": False}


def test_cake_vendor_repairs_what_it_did_not_understand() -> None:
    chat = Chat("cake_vendor")
    assert acts(chat.say("asdfgh")) == [
        "Sorry, I didn't catch that. We bake cakes, cupcakes and cookies.",
        "What can I get for you today?"]
    chat.say("cupcakes")
    assert acts(chat.say("maybe")) == ["Sorry, I didn't catch that. Was that a yes or a no?",
                                       "Do you have any cavities?"]
    assert chat.var("cavities") is None
    chat.say("no")
    chat.say("no")
    assert acts(chat.say("pistachio")) == ["Sorry, I didn't catch that.",
                                           "Our cupcakes come in chocolate or vanilla.",
                                           "Which flavor would you prefer?"]


def test_cake_vendor_change_of_mind_replaces_the_order() -> None:
    chat = Chat("cake_vendor")
    chat.say("a cake")
    chat.say("no")
    chat.say("no")
    chat.say("a layer cake")
    assert acts(chat.say("actually, I changed my mind")) == [
        "No problem. What would you like instead?"]
    assert acts(chat.say("cupcakes")) == ["Sure.", "Which flavor would you prefer?"]
    turn = chat.say("vanilla")
    assert result(turn) == {"product": "cupcakes", "type": "cupcakes", "flavor": "vanilla",
                            "sugarless": False}


def test_cake_vendor_flavor_first_then_product() -> None:
    chat = Chat("cake_vendor")
    assert acts(chat.say("chocolate")) == [
        "Lovely. Would you like a chocolate cake, cupcakes or cookies?"]
    assert chat.var("order") == {"flavor": "chocolate"}


def test_cake_vendor_resumes_exactly_from_saved_state() -> None:
    """Persisting after every turn and restoring in a fresh session changes nothing (§9.2)."""
    said = ["I'd like a cake", "nope", "yes, I am", "What flavors do you have?", "sure", "lemon",
            "chocolate then"]
    straight = Chat("cake_vendor")
    expected = [acts(straight.say(text)) for text in said]
    session = Session(program("cake_vendor"), seed=0)
    session.start()
    got = []
    for text in said:
        state = json.loads(json.dumps(session.to_state()))
        session = Session.from_state(program("cake_vendor"), state)
        got.append(acts(session.input(text=text)))
    assert got == expected
