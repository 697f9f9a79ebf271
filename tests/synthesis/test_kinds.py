"""A searched rule learned from the user's turns does not answer a backend event it was
never seen to answer: the event gets what followed it in training instead."""

from __future__ import annotations

from dmpl_core import load_program, validate
from dmpl_core.synthesis import ModelReplayer, PolicyReplayer, build_graph
from dmpl_core.synthesis._backoff import context_layers, layered
from dmpl_core.synthesis._kinds import kinds_seen
from dmpl_core.synthesis._model import ANY, NONE, USER, Rule
from dmpl_core.synthesis.andor import AndOrGraph
from dmpl_core.synthesis.emit import emit_document, grouped
from dmpl_core.synthesis.transcripts import Transcript

from ._spec import spec_transcript

_t = spec_transcript


def _log() -> list[Transcript]:
    """The backend answers only the bot's queries; after the forecast the user always
    speaks: thanks (goodbye) or asks again (the forecast again)."""
    thanks = [_t(f"a{i}", "U:weather", "query", "E:ok", "inform", "U:thanks", "bye")
              for i in range(6)]
    again = [_t(f"b{i}", "U:weather", "query", "E:ok", "inform", "U:again", "inform",
                "U:thanks", "bye") for i in range(2)]
    return [*thanks, *again]


def _pid(g: AndOrGraph, act: str) -> int:
    return next(i for i, p in enumerate(g.patterns) if p.acts == (act,))


def test_a_rule_seen_only_on_user_turns_stops_answering_backend_events() -> None:
    g = build_graph(_log(), pseudo_intents=False)
    inform, bye = _pid(g, "inform"), _pid(g, "bye")
    # "after the forecast, after any input → goodbye, unless the user asks again": as cheap
    # as the search can make it, since no event ever came after the forecast
    searched = Rule(bye, frozenset({f"at:{inform}"}), frozenset({NONE, "in:again"}))
    (kept,) = kinds_seen(g, [searched])
    assert kept == Rule(bye, frozenset({f"at:{inform}", USER}), frozenset({"in:again"}))
    before = ModelReplayer(g, layered(context_layers(g), [searched]))
    after = ModelReplayer(g, layered(context_layers(g), [kept]))
    # the bot informed where the log queried, and the backend's answer arrives: goodbye
    # before; now the event's own evidence answers (after "ok", the forecast)
    late = _t("n", "U:weather", "E:ok", "U:again", "E:ok")
    assert before.free_run(late) == ["query", "inform", "inform", "bye"]
    assert after.free_run(late) == ["query", "inform", "inform", "inform"]
    # the training transcripts replay as before
    for t in _log():
        assert after.free_run(t) == before.free_run(t)


def test_rules_seen_on_events_or_without_input_are_kept() -> None:
    g = build_graph(_log(), pseudo_intents=False)
    query, inform, bye = _pid(g, "query"), _pid(g, "inform"), _pid(g, "bye")
    on_event = Rule(inform, frozenset({f"at:{query}", ANY}))  # held on "ok" in training
    unprompted = Rule(bye, frozenset({f"at:{inform}"}))  # applied where nobody spoke, too
    named = Rule(bye, frozenset({"in:thanks"}))  # a user label: never an event anyway
    users = Rule(bye, frozenset({f"at:{inform}", USER}))  # already the user's
    rules = [on_event, unprompted, named, users]
    assert kinds_seen(g, rules) == rules


def test_the_document_says_it_and_answers_the_event_as_the_executor_does() -> None:
    g = build_graph(_log(), pseudo_intents=False)
    inform, bye = _pid(g, "inform"), _pid(g, "bye")
    rules = grouped(layered(context_layers(g), kinds_seen(
        g, [Rule(bye, frozenset({f"at:{inform}"}), frozenset({NONE, "in:again"}))])))
    doc = emit_document(g, rules, g.events, [bye])
    assert validate(doc).valid
    notes = [b["note"] for b in doc["main"]["@do"][1]["@fork"]]
    assert any(n.startswith("after saying “inform”: when the user says anything and unless")
               for n in notes)
    late = _t("n", "U:weather", "E:ok", "U:again", "E:ok")
    assert PolicyReplayer(load_program(doc)).free_run(late) == ModelReplayer(g, rules).free_run(late)
