"""Re-plan reasons name their branches, and a barge-in says so (the studio's "Why")."""

from __future__ import annotations

from typing import Any

from dmpl_core import Session, load_program

SWITCH: dict[str, Any] = {
    "dmpl": "1.0",
    "main": {"@fork": [
        {"note": "stop", "if": ["input", "`stop`"], "@act": "`Stopped.`"},
        {"note": "ask", "@do": [{"@act": "`One`"}, {"@act": "`Two`"},
                                {"await": ["input"], "@act": "`Thanks.`"}]},
    ]},
}


def test_a_first_eligible_switch_names_both_branches() -> None:
    s = Session(load_program(SWITCH), seed=0)
    s.start()
    turn = s.input("stop")
    (replan,) = [t for t in turn.trace if t["type"] == "replan"]
    assert (replan["switch"], replan["recorded"], replan["chosen"]) == ("first_eligible", 1, 0)
    assert replan["reason"] == (
        "Switched to branch 1 (stop): it applies now, and this fork takes the first option that "
        "applies, which comes before branch 2 (ask) (under way until then).")
    assert "barge_in" not in replan and turn.acts[0] == "Stopped."


def test_a_barge_in_says_so_in_the_reason() -> None:
    s = Session(load_program(SWITCH), seed=0)
    first = s.start(should_stop=lambda: len(s.events) >= 1)  # stopped after "One"
    assert first.status == "running"
    turn = s.input("stop", cancelled=[])
    (replan,) = [t for t in turn.trace if t["type"] == "replan"]
    assert replan["barge_in"] is True and replan["switch"] == "first_eligible"
    assert replan["reason"].startswith("The user spoke while the bot was still talking "
                                       "(barge-in), so the path under way was reconsidered. "
                                       "Switched to branch 1 (stop)")
