"""Waiting as an outcome: where the transcripts leave the turn to the user (or end), the
learned policy waits there instead of saying the act that follows only now and then."""

from __future__ import annotations

from dmpl_core import load_program, validate
from dmpl_core.synthesis import ModelReplayer, PolicyReplayer, build_graph, synthesize
from dmpl_core.synthesis._backoff import context_layers, context_rules, layered
from dmpl_core.synthesis._model import WAIT, Rule
from dmpl_core.synthesis.emit import rules_of
from dmpl_core.synthesis.mcmc import Options
from dmpl_core.synthesis.transcripts import Transcript

from ._spec import spec_transcript

FAST = Options(iterations=300, chains=2)


_t = spec_transcript


def _log() -> list[Transcript]:
    """After asking for the city, the user answers (4 times) or hangs up (3 times); once the
    bot queried right after asking, without an answer."""
    answered = [_t(f"a{i}", "U:weather", "ask", "U:city", "query", "E:ok", "inform")
                for i in range(4)]
    stuck = [_t(f"s{i}", "U:weather", "ask") for i in range(3)]
    eager = [_t("e0", "U:hello", "ask", "query", "E:ok", "inform")]
    return [*answered, *stuck, *eager]


def test_the_parse_graph_records_where_the_system_waited() -> None:
    g = build_graph([_t("a", "hi", "U:x", "ask", "U:y", "U:z"), _t("b", "U:x", "?", "U:y", "ok"),
                     _t("c", "U:x", "ask", "query")], pseudo_intents=False)
    # after "hi" (the user spoke next) and after "ask"; not between two user turns
    assert g.graphs[0].waits == {1, 3}
    # at the start (the user opened) and at the end; not after the custom system turn
    assert g.graphs[1].waits == {0, 3}
    assert g.graphs[2].waits == {0, 2}  # "ask" and "query" are one pattern: it ends the log


def test_the_back_off_waits_where_the_log_mostly_waits() -> None:
    g = build_graph(_log(), pseudo_intents=False)
    ask = next(i for i, p in enumerate(g.patterns) if p.acts == ("ask",))
    rules = context_rules(g)
    assert Rule(WAIT, frozenset({f"at:{ask}", "input:none"})) in rules
    # at the start nobody waits for the bot: every log opens with the user
    assert Rule(WAIT, frozenset({"at:start", "input:none"})) in rules
    # after the forecast nothing but waiting followed: one rule says it, not one per prev_act
    query, inform = (next(i for i, p in enumerate(g.patterns) if p.acts == (a,))
                     for a in ("query", "inform"))
    assert Rule(WAIT, frozenset({f"at:{inform}", "input:none"})) in rules
    assert Rule(WAIT, frozenset({f"prev:{query}", f"at:{inform}", "input:none"})) not in rules
    rep = ModelReplayer(g, rules)
    assert rep.free_run(_t("n", "U:weather")) == ["ask"]
    assert rep.free_run(_t("n", "U:weather", "U:city", "E:ok")) == ["ask", "query", "inform"]


def test_the_wait_speaks_before_a_searched_rule_of_the_same_step() -> None:
    # the search may find "after asking → query" (no input condition: the cheapest rule that
    # explains the answered logs); it must not fire in the burst of the question itself
    g = build_graph(_log(), pseudo_intents=False)
    ask = next(i for i, p in enumerate(g.patterns) if p.acts == ("ask",))
    query = next(i for i, p in enumerate(g.patterns) if p.acts == ("query",))
    rules = layered(context_layers(g), [Rule(query, frozenset({f"at:{ask}"}))])
    rep = ModelReplayer(g, rules)
    assert rep.free_run(_t("n", "U:weather")) == ["ask"]
    assert rep.free_run(_t("n", "U:weather", "U:strange")) == ["ask", "query"]


def test_a_wait_behind_an_act_of_the_same_context_is_not_kept() -> None:
    # four acts in a row are two patterns, (a, b) then (c, d): after (a, b) the bot goes on
    # 3 times and waits once, so that wait would never be reached
    g = build_graph([*[_t(f"q{i}", "U:x", "a", "b", "c", "d") for i in range(3)],
                     _t("w", "U:x", "a", "b", "U:y", "c", "d")], pseudo_intents=False)
    ab = g.patterns.index(next(p for p in g.patterns if p.acts == ("a", "b")))
    rules = context_rules(g)
    assert Rule(WAIT, frozenset({f"at:{ab}", "input:none"})) not in rules
    assert any(r.pattern != WAIT and r.must == {f"at:{ab}", "input:none"} for r in rules)
    assert ModelReplayer(g, rules).free_run(_t("n", "U:x")) == ["a", "b", "c", "d"]


def test_the_learned_policy_waits_after_the_question() -> None:
    result = synthesize(_log(), seed=0, options=FAST, pseudo_intents=False)
    doc = result.document
    assert validate(doc).valid
    waits = [b for b in rules_of(doc)[:-1] if not b["@do"]]
    assert waits and all("→ wait for the user" in b["note"] for b in waits)
    assert any("held 3 of" in b["note"] or "held 4 of" in b["note"] for b in waits)
    rep = PolicyReplayer(load_program(doc))
    assert rep.free_run(_t("n", "U:weather")) == ["ask"]
    assert rep.free_run(_t("n", "U:weather", "U:city", "E:ok")) == ["ask", "query", "inform"]
    # the training replay: every transcript that waits after the question is replayed exactly
    for t in _log()[:7]:
        assert rep.free_run(t) == [x.intent for x in t.turns if x.speaker == "system"]
