"""Exact teacher forcing on hand-written policies, where the expected figures follow from
reading the policy and the transcript."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from dmpl_core import load_program
from dmpl_core.synthesis import PolicyReplayer, Transcript, Turn, evaluate


def sys(intent: str | None) -> Turn:
    return Turn("system", intent, None)


def user(text: str, intent: str | None = None) -> Turn:
    return Turn("user", intent, text)


def transcript(*turns: Turn) -> Transcript:
    return Transcript("t", tuple(turns))


def correct(program: Any, t: Transcript, max_runs: int | None = None) -> list[bool]:
    rep = PolicyReplayer(program) if max_runs is None else PolicyReplayer(program, max_runs=max_runs)
    return [p == a for _, p, a in rep.teacher_forced(t)]


FOLLOW = transcript(sys("greet"), user("hi"), sys("q1"), user("a"), sys("q2"), user("b"), sys("bye"))
SWAP = transcript(sys("greet"), user("hi"), sys("q2"), user("a"), sys("q1"), user("b"), sys("bye"))

# Asks q1 then q2 with no choice at all: nothing can make it ask q2 first.
FIXED = {"@do": [
    {"@act": "`greet`"},
    {"await": ["input"], "@act": "`q1`"},
    {"await": ["input"], "@act": "`q2`"},
    {"await": ["input"], "@act": "`bye`"},
]}

# The same order chosen by a greedy fork over fluents: another branch is eligible, so a
# transcript that asks q2 first can be followed.
BY_FORK: dict[str, Any] = {
    "dmpl": "1.0",
    "fluents": {"greeted": False, "a1": False, "a2": False},
    "main": {"@fork": [
        {"if": ["!", "greeted"], "@do": [{"@act": "`greet`"}, {"@set": "`greeted`", "val": True}]},
        {"if": ["&&", ["input"], ["!", "a1"]], "@do": [{"@act": "`q1`"}, {"@set": "`a1`", "val": True}]},
        {"if": ["&&", ["input"], ["!", "a2"]], "@do": [{"@act": "`q2`"}, {"@set": "`a2`", "val": True}]},
        {"if": ["input"], "@act": {"`intent`": "`bye`", "`text`": "`Goodbye!`"}},
    ]},
}


def test_a_policy_without_choices_scores_the_order_it_follows() -> None:
    prog = load_program(FIXED)
    assert correct(prog, FOLLOW) == [True, True, True, True]
    # q2 is predicted q1 (wrong), the session said q1 there; then q1 is predicted q2
    assert correct(prog, SWAP) == [True, False, False, True]


def test_a_fork_is_made_to_follow_the_observed_act() -> None:
    prog = load_program(BY_FORK)
    assert correct(prog, FOLLOW) == [True, True, True, True]
    # q2 is mispredicted once; the fork is made to ask q2, so q1 comes next as predicted
    assert correct(prog, SWAP) == [True, False, True, True]
    preds = PolicyReplayer(prog).teacher_forced(SWAP)
    assert preds == [(0, "greet", "greet"), (2, "q1", "q2"), (4, "q1", "q1"), (6, "bye", "bye")]
    # without the search the session keeps its own choice, and the next turn is wrong too
    assert correct(prog, SWAP, max_runs=0) == [True, False, False, True]


def test_an_act_no_fork_can_produce_is_replaced_by_the_policys_own_act() -> None:
    prog = load_program(BY_FORK)
    t = transcript(sys("greet"), user("hi"), sys("other"), user("a"), sys("q2"), sys("q1"))
    # "other": predicted q1, unreachable, so q1 stands in for it; q2 follows as predicted.
    # The second system turn of that run: the session has no act left, and no fork can add one.
    preds = PolicyReplayer(prog).teacher_forced(t)
    assert preds == [(0, "greet", "greet"), (2, "q1", "other"), (4, "q2", "q2"), (5, None, "q1")]


def test_unlabelled_system_turns_are_not_scored_but_stand_for_an_act() -> None:
    prog = load_program(FIXED)
    # the first custom turn has no act of the policy left to stand for; the second one
    # takes q1, the policy's act after "hi", so q1 then has nothing left to predict it
    t = transcript(sys("greet"), sys("custom"), user("hi"), sys(None), sys("q1"))
    assert PolicyReplayer(prog).teacher_forced(t) == [(0, "greet", "greet"), (4, None, "q1")]


# Greedy order asks q1 after the first input; a lower branch may instead say free text (an
# act without intent), and after free text the policy thanks the user.
CHATTY: dict[str, Any] = {
    "dmpl": "1.0",
    "fluents": {"greeted": False, "asked": False, "chatted": False},
    "main": {"@fork": [
        {"if": ["!", "greeted"], "@do": [{"@act": "`greet`"}, {"@set": "`greeted`", "val": True}]},
        {"if": ["&&", ["input"], "chatted"], "@act": "`thanks`"},
        {"if": ["&&", ["input"], ["!", "asked"]], "@do": [
            {"@act": "`q1`"}, {"@set": "`asked`", "val": True}]},
        {"if": ["&&", ["input"], ["!", "chatted"]], "@do": [
            {"@act": {"`text`": "`One moment, please.`"}}, {"@set": "`chatted`", "val": True}]},
    ]},
}


def test_an_unlabelled_turn_takes_a_branch_whose_act_is_unlabelled() -> None:
    prog = load_program(CHATTY)
    t = transcript(sys("greet"), user("hi"), Turn("system", "custom", "Let me check."),
                   user("ok"), sys("thanks"))
    # the fork is made to say free text where the wizard did, so the policy knows it did
    assert PolicyReplayer(prog).teacher_forced(t) == [(0, "greet", "greet"), (4, "thanks", "thanks")]
    # without the search q1 stands in for the custom turn; after "ok" the policy's next act
    # is its free text, which has no intent: a wrong prediction (null), and no fork says thanks
    assert PolicyReplayer(prog, max_runs=0).teacher_forced(t) == [
        (0, "greet", "greet"), (4, None, "thanks")]


def test_an_unlabelled_act_never_matches_a_labelled_turn_and_is_not_collected() -> None:
    prog = load_program(CHATTY)
    t = transcript(sys("greet"), user("hi"), sys("q1"), user("ok"), sys("thanks"))
    # after q1 and "ok" the only eligible branch says free text: the prediction is null
    assert PolicyReplayer(prog).teacher_forced(t) == [
        (0, "greet", "greet"), (2, "q1", "q1"), (4, None, "thanks")]
    # the free run collects nothing for the free text
    assert PolicyReplayer(prog).free_run(t) == ["greet", "q1"]


# After an input the policy says ack and then, in the next pass, q1. A branch that changes
# nothing new (``seen`` is already true) lets the session stop after ack.
STOPPABLE = {
    "dmpl": "1.0",
    "fluents": {"acked": False, "a1": False, "seen": False},
    "main": {"@fork": [
        {"if": ["&&", ["input"], ["!", "acked"]], "@do": [
            {"@act": "`ack`"}, {"@set": "`acked`", "val": True}, {"@set": "`seen`", "val": True}]},
        {"if": ["&&", "acked", ["!", "a1"]], "@do": [{"@act": "`q1`"}, {"@set": "`a1`", "val": True}]},
        {"if": "seen", "@set": "`seen`", "val": True},
        {"if": ["input"], "@act": "`bye`"},
    ]},
}


def test_the_session_is_made_to_stop_where_the_transcript_hands_over() -> None:
    prog = load_program(STOPPABLE)
    t = transcript(user("hi"), sys("ack"), user("well"), sys("q1"))
    # the user spoke after ack, so the parse where the session stopped there is kept: q1
    # is still to come after the next input
    assert PolicyReplayer(prog).teacher_forced(t) == [(1, "ack", "ack"), (3, "q1", "q1")]
    # left alone it says q1 at once, and after "well" only the silent branch is first
    assert PolicyReplayer(prog).free_run(t) == ["ack", "q1"]
    assert PolicyReplayer(prog, max_runs=0).teacher_forced(t) == [(1, "ack", "ack"), (3, None, "q1")]


def test_random_and_planning_forks_are_followed_too() -> None:
    for scheme in ({"random": True}, {"depth": 2}):
        doc = {**BY_FORK, "main": {**BY_FORK["main"], "scheme": scheme}}
        prog = load_program(doc)
        flags = correct(prog, SWAP)
        # whatever the scheme picks, a fork that can ask q2 is made to; then q1 is the only
        # question left, and only the first question turn can be wrong
        assert flags[0] and flags[2] and flags[3]


def test_events_are_inputs_and_an_ended_session_predicts_nothing() -> None:
    prog = load_program({"@do": [
        {"await": ["input", "`query_success`"], "@act": "`inform`"},
        {"@pop": None},
    ]})
    t = transcript(Turn("event", "query_success", None), sys("inform"), user("thanks"), sys("bye"))
    assert PolicyReplayer(prog).teacher_forced(t) == [(1, "inform", "inform"), (3, None, "bye")]


def test_the_report_pools_accuracy_and_averages_alignment() -> None:
    prog = load_program(BY_FORK)
    report = evaluate(PolicyReplayer(prog), [FOLLOW, SWAP])
    assert report["summary"]["n_scored"] == 8
    assert report["summary"]["accuracy"] == pytest.approx(7 / 8)
    # free run: greet q1 q2 bye on both. FOLLOW aligns 4 matches: 4/4. SWAP's best
    # alignment keeps greet, q1, bye and gaps q2 on each side: 3 - 2 = 1, so 1/4.
    assert report["summary"]["alignment"] == pytest.approx((1.0 + 0.25) / 2)
    free = ["greet", "q1", "q2", "bye"]
    assert [e["free_run"] for e in report["transcripts"]] == [free, free]


def test_the_cake_vendor_example_against_the_cake_transcripts(data_dir: Path) -> None:
    from dmpl_core.examples import example_path
    from dmpl_core.synthesis import load_transcripts

    from ._cake_intents import with_intents

    doc = with_intents(json.loads(example_path("cake_vendor").read_text(encoding="utf-8")))
    prog = load_program(doc)
    report = evaluate(PolicyReplayer(prog), load_transcripts([data_dir / "cake"]))
    misses = {e["id"]: [(x["index"], x["predicted"], x["actual"]) for x in e["teacher_forced"]
                        if x["predicted"] != x["actual"]] for e in report["transcripts"]}
    # The example greets with one act ("Hi there! Welcome to our bakery.") where the
    # transcripts have two: greeting.welcome is predicted by the next question, which then
    # has nothing left to predict it. After a sugar-free order it adds "As promised, it's
    # sweetened with Xylitol." before goodbye. Everything else is the store policy it implements.
    start = [(1, "question.what.user-wants", "greeting.welcome"), (2, None, "question.what.user-wants")]
    xylitol = {"cake-01": 19, "cake-04": 15}
    for tid, got in misses.items():
        extra = [(xylitol[tid], "statement.xylitol", "greeting.bye")] if tid in xylitol else []
        assert got == start + extra, tid
    n = report["summary"]["n_scored"]
    assert report["summary"]["accuracy"] == pytest.approx((n - 2 * 7 - 2) / n)
