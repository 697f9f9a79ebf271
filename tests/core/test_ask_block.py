"""The studio's Ask-for block is plain DMPL (docs/language.md): the coffee-order bot as the
studio compiles it (web/src/dmpl/coffee.test.ts checks the file is exactly that) behaves as a
writer expects: values understood through the NLU, a re-prompt, and a later change of mind
(§5.4: an earlier eligible branch of a greedy fork preempts the recorded one)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from dmpl_core import Session, load_program, validate

DOC: dict[str, Any] = json.loads((Path(__file__).parent / "data" / "coffee_order.json").read_text())
ASK = "What size would you like, small or large?"


def talk(*inputs: str) -> tuple[list[list[Any]], Session]:
    s = Session(load_program(DOC), seed=0)
    turns = [list(s.start().acts)]
    turns += [list(s.input(text).acts) for text in inputs]
    return turns, s


def test_the_document_is_valid_without_warnings() -> None:
    report = validate(DOC)
    assert report.errors == []
    assert report.warnings == []


def test_straight_path_ends_with_the_values() -> None:
    turns, s = talk("small", "yes")
    assert turns == [["Hi! Welcome to the coffee bar.", ASK], ["small, got it.", "Would you like milk?"],
                     ["So that's one small coffee, milk: yes.", "Goodbye!"]]
    assert s.status == "ended"


def test_paraphrases_go_through_the_nlu() -> None:
    assert talk("a large one please")[0][1] == ["large, got it.", "Would you like milk?"]
    assert talk("small please")[0][1] == ["small, got it.", "Would you like milk?"]


def test_an_unknown_answer_is_asked_again_and_waits() -> None:
    turns, s = talk("purple", "big", "no")
    assert turns[1] == ["Sorry, I didn't get that. Small or large?"]
    assert turns[2] == ["large, got it.", "Would you like milk?"]
    assert turns[3] == ["So that's one large coffee, milk: no.", "Goodbye!"]
    assert s.status == "ended"


def test_changing_the_size_during_the_milk_question() -> None:
    turns, s = talk("small", "actually large", "yes")
    # The handler re-fills the size; the next pass greets no more (once) and asks about milk again.
    assert turns[2] == ["large, got it.", "Would you like milk?"]
    assert turns[3] == ["So that's one large coffee, milk: yes.", "Goodbye!"]
    assert s.variables["size"] == "large"


def test_a_first_answer_is_not_taken_as_a_change() -> None:
    # Before the size is known the handler is not eligible: the question itself takes "large".
    turns, _ = talk("large")
    assert turns[1] == ["large, got it.", "Would you like milk?"]
