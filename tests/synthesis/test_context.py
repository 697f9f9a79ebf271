"""The context decision list: two acts back, the kind of input, gaps, leave-one-out labels."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from dmpl_core.synthesis import ModelReplayer, Options, build_graph, load_transcripts
from dmpl_core.synthesis._backoff import GAP, context_rules, contexts, gains
from dmpl_core.synthesis._model import SURE, UNREAD, Compiled, Read, Rule, run_groups
from dmpl_core.synthesis.transcripts import Transcript

from ._spec import spec_transcript

_t = spec_transcript


def test_firing_moves_the_step_into_prev_act() -> None:
    g = build_graph([_t("a", "U", "x", "U", "y")], pseudo_intents=False)
    c = Compiled(g)
    x, y = (g.patterns.index(p) for p in g.patterns)
    state = c.fire(c.fire(c.initial, x), y)
    assert state & c.bit[f"at:{y}"] and state & c.bit[f"prev:{x}"]
    assert not state & c.bit[f"at:{x}"] and not state & c.bit["prev:start"]


def test_two_acts_back_decide_where_one_does_not() -> None:
    # after "query" + success: "inform" when the query followed a user turn, "query" again
    # when it followed another query: only prev_act tells them apart
    train = [_t(f"t{i}", "U", "query", "E:ok", "query", "E:ok", "inform", "U", "query", "E:ok",
                "inform") for i in range(3)]
    g = build_graph(train, pseudo_intents=False)
    rep = ModelReplayer(g, context_rules(g))
    test = _t("n", "U", "query", "E:ok", "query", "E:ok", "inform")
    assert [p for _, p, _ in rep.teacher_forced(test)] == ["query", "query", "inform"]


def test_an_event_is_not_a_user_turn() -> None:
    g = build_graph([_t("a", "U", "ask", "U", "query", "E:ok", "inform")], pseudo_intents=False)
    rep = ModelReplayer(g, context_rules(g))
    # the event after "ask" is unseen there: the user-turn rule (ask, user) -> query must not fire
    assert rep.free_run(_t("b", "U", "E:ok")) == ["ask", "inform"]


def test_an_unlabelled_system_turn_breaks_the_context() -> None:
    g = build_graph([_t("a", "U", "m", "U", "?", "U", "query"), _t("b", "U", "m", "U", "pets")],
                    pseudo_intents=False)
    rows = list(contexts(g, g.graphs[0]))
    assert [r.last for r in rows][-1] == GAP
    rep = ModelReplayer(g, context_rules(g))
    # "query" followed "m" only across the custom turn: after "m" the list says "pets"
    assert [p for _, p, _ in rep.teacher_forced(_t("c", "U", "m", "U", "pets"))] == ["m", "pets"]


def _label_rules(rules: list[Rule]) -> set[frozenset[str]]:
    return {r.must for r in rules if any(k.startswith("in:") for k in r.must) and len(r.must) == 2}


def test_leave_one_out_keeps_labels_unless_they_hurt() -> None:
    good = [_t(f"g{i}", "U", "hi", "U:yes", "go", "U:no", "stop") for i in range(3)]
    g = build_graph(good, pseudo_intents=False)
    per = [list(contexts(g, pg)) for pg in g.graphs]
    hi = g.patterns.index(next(p for p in g.patterns if p.acts == ("hi",)))
    gain = gains(per, lambda c: (c.last, c.label) if c.label else None, lambda c: (c.last, c.kind))
    assert gain[(hi, "yes")] == 0  # the back-off already says "go" after "hi"
    # after "hi", x is followed by a in one transcript and by b in another: held out, each
    # predicts the other's, where the back-off is right once; y is seen once, so untested
    noisy = [_t("n0", "U", "hi", "U:x", "a"), _t("n1", "U", "hi", "U:x", "b"),
             _t("n2", "U", "hi", "U:y", "a")]
    g = build_graph(noisy, pseudo_intents=False)
    keys = {k for m in _label_rules(context_rules(g)) for k in m if k.startswith("in:")}
    assert keys == {"in:y"}


def test_label_rules_count_the_trained_labels_and_check_the_guessed_ones() -> None:
    # the NLU is trained on a/b (``labelled``); on each held-out transcript it reads the
    # turn as the graph says (n0 and n1: b, n2: a). Held out, (start, b) predicts y where
    # the back-off says x, which was right: it is dropped; (start, a) costs nothing
    said = [("a", "x"), ("a", "x"), ("b", "y")]
    read = ["b", "b", "a"]
    labelled = build_graph([_t(f"n{i}", f"U:{u}", act) for i, (u, act) in enumerate(said)],
                           pseudo_intents=False)
    graph = build_graph([_t(f"n{i}", f"U:{r}", act) for i, ((_, act), r)
                         in enumerate(zip(said, read, strict=True))], pseudo_intents=False)
    assert _label_rules(context_rules(labelled)) == {frozenset({"at:start", "in:a"}),
                                                     frozenset({"at:start", "in:b"})}
    # the label rules are those of ``labelled`` (n2's "a" leads to y in ``graph``, not here)
    kept = context_rules(graph, labelled)
    assert _label_rules(kept) == {frozenset({"at:start", "in:a"})}
    x = labelled.patterns.index(next(p for p in labelled.patterns if p.acts == ("x",)))
    assert next(r for r in kept if r.must == {"at:start", "in:a"}).pattern == x


def test_a_label_alone_speaks_where_the_history_is_new() -> None:
    # "bye" was only heard after "hi"; after "menu" the history says nothing, and the kind
    # of input alone would say "hi" (the most frequent pattern after a user turn)
    train = [_t("t0", "U", "hi", "U:bye", "goodbye"), _t("t1", "U", "hi", "U:bye", "goodbye"),
             _t("t2", "U", "hi", "U:ok", "menu")]
    g = build_graph(train, pseudo_intents=False)
    rep = ModelReplayer(g, context_rules(g))
    test = _t("n", "U", "hi", "U:ok", "menu", "U:bye", "goodbye")
    assert [p for _, p, _ in rep.teacher_forced(test)] == ["hi", "menu", "goodbye"]
    without = [r for r in context_rules(g) if r.must != {"in:bye"}]
    rep = ModelReplayer(g, without)
    assert [p for _, p, _ in rep.teacher_forced(test)] == ["hi", "menu", "hi"]


def _unread_train() -> list[Transcript]:
    # after "ask", a "yes" is followed by "go"; what the NLU cannot read ("hm": an
    # unlabelled turn, and no intent matches it) is followed by "repeat", twice
    rows = [("U:yes", "go"), ("U:yes", "go"), ("U", "repeat"), ("U", "repeat"), ("U:yes", "go")]
    return [_t(f"t{i}", "U:hello", "ask", u, act) for i, (u, act) in enumerate(rows)]


def test_an_unread_user_turn_is_a_context_of_its_own() -> None:
    g = build_graph(_unread_train(), pseudo_intents=False)
    rules = context_rules(g)
    ask = g.patterns.index(next(p for p in g.patterns if p.acts == ("ask",)))
    assert any(r.must == {f"at:{ask}", UNREAD} for r in rules)
    test = _t("n", "U:hello", "ask", "U", "repeat")
    assert [p for _, p, _ in ModelReplayer(g, rules).teacher_forced(test)] == ["ask", "repeat"]
    # (ask, a user turn) alone says "go", seen three times against two
    rest = [r for r in rules if UNREAD not in r.must]
    assert [p for _, p, _ in ModelReplayer(g, rest).teacher_forced(test)] == ["ask", "go"]
    # an unread turn seen once after a step is not a majority: no rule for it
    once = _unread_train()[:3] + _unread_train()[4:]
    g = build_graph(once, pseudo_intents=False)
    assert not any(UNREAD in r.must for r in context_rules(g))


def test_the_document_tests_an_unread_input_as_the_executor_does() -> None:
    from dmpl_core import load_program, validate
    from dmpl_core.synthesis import PolicyReplayer, evaluate, synthesize

    train = _unread_train()
    s = synthesize(train, seed=0, pseudo_intents=False)
    assert validate(s.document).valid
    assert any(UNREAD in r.must for r in s.rules)
    test = [_t("n", "U:hello", "ask", "U", "repeat"), _t("m", "U:hello", "ask", "U:yes", "go")]
    real = evaluate(PolicyReplayer(load_program(s.document)), test)
    model = evaluate(ModelReplayer(s.graph, s.rules, load_program(s.document).classifier),
                     test)
    assert real == model
    assert real["summary"]["accuracy"] == 1.0


def test_a_label_that_beats_the_history_leave_one_out_speaks_before_it() -> None:
    # "bye" follows a different act in each transcript, and each time the goodbye follows it.
    # Held out, t1's (b, bye) and t3's (a, bye) are unseen in the others, whose history says
    # c and b (wrong) where the label alone says goodbye (right): gain 2 (t2's (c, bye) has no
    # history elsewhere and is not counted), so the label alone comes before the history.
    train = [_t("t1", "U:hi", "greet", "U:q", "a", "U:q", "b", "U:bye", "goodbye"),
             _t("t2", "U:hi", "greet", "U:q", "a", "U:q", "b", "U:q", "c", "U:bye", "goodbye"),
             _t("t3", "U:hi", "greet", "U:q", "a", "U:bye", "goodbye")]
    g = build_graph(train, pseudo_intents=False)
    rules = context_rules(g)
    said = [r for r in rules if r.must == frozenset({"in:bye"})]
    history = [r for r in rules if r.must == frozenset({"at:0", "input:user"})]
    assert said and history and rules.index(said[0]) < rules.index(history[0])
    rep = ModelReplayer(g, rules)
    # after the greeting "bye" was never said in training: the label decides, not the
    # history's "after greet, a user turn → a"; other labels still follow the history
    assert rep.free_run(_t("n", "U:hi", "U:bye")) == ["greet", "goodbye"]
    assert rep.free_run(_t("m", "U:hi", "U:q")) == ["greet", "a"]


def test_a_confident_reading_speaks_before_the_history() -> None:
    # After "greet", the history says "a" (t1, t2); "bye" was only said after "a". Read with
    # confidence, "bye" means goodbye wherever it comes; read unsure, the history decides.
    train = [_t("t1", "U:hi", "greet", "U:q", "a", "U:bye", "goodbye"),
             _t("t2", "U:hi", "greet", "U:q", "a", "U:q", "b")]
    g = build_graph(train, pseudo_intents=False)
    assert not any(SURE in r.must for r in context_rules(g))  # only when asked
    rules = context_rules(g, sure={"bye"})
    # right after the (last_act, label) rules, before label first and the history
    at = next(k for k, r in enumerate(rules) if SURE in r.must)
    assert rules[at].must == frozenset({"in:bye", SURE})
    assert all(any(k.startswith("at:") for k in r.must) and r.must & {"in:bye", "in:hi", "in:q"}
               for r in rules[:at])
    rep = ModelReplayer(replace(g, sure=0.6), rules)
    hi, bye = Read("hi", 1.0), Read("bye", 0.8)
    assert rep.c.input_masks(bye)[0] & rep.c.bit[SURE]
    assert not rep.c.input_masks(Read("bye", 0.5))[0] & rep.c.bit[SURE]

    def acts(*labels: str) -> list[str]:
        pats = g.patterns
        return [pats[p].acts[0] for grp in run_groups(rep.c, rep.rules, list(labels)) for p in grp]

    assert acts(hi, bye) == ["greet", "goodbye"]
    assert acts(hi, Read("bye", 0.5)) == ["greet", "a"]
    # a label that came with the input (a plain string) is certain
    assert acts("hi", "bye") == ["greet", "goodbye"]


def test_the_confident_layer_is_kept_only_where_it_replays_the_training_better() -> None:
    """One sentence said before different acts (a log's "yes"): answered by its label alone,
    the layer loses to the history on the training transcripts, so the policy leaves it out;
    where a reading settles what the history cannot, it is kept."""
    from dmpl_core.synthesis import synthesize

    opts = Options(iterations=100, chains=1)
    shared = [_t(f"t{k}", "U:hi", "greet", "U:yes please", "a", "U:what now", "b",
                 "U:yes please", "c") for k in range(4)]
    assert synthesize(shared, seed=0, options=opts).report["nlu_sure"] is None
    # Three STAR bank-balance conversations, where confident readings of the account
    # details and the thanks replay better than the history.
    bank = load_transcripts([Path(__file__).parent / "data" / "star-bank"])
    s = synthesize(bank, seed=0)
    assert s.report["nlu_sure"] == 0.6 and any(SURE in r.must for r in s.rules)


def test_an_earlier_answer_decides_what_follows_a_label_where_leaving_out_shows_it() -> None:
    # after q2 and "no": "sugar" when q1 was answered "yes" (two transcripts), else "type"
    # (three): the (q2, "no") rule says "type"; the earlier "yes" is what tells them apart
    def one(name: str, first: str, after: str) -> Transcript:
        return _t(name, "U", "q1", f"U:{first}", "q2", "U:no", after)

    train = [one("y1", "yes", "sugar"), one("y2", "yes", "sugar"),
             *(one(f"n{i}", "no", "type") for i in range(3))]
    g = build_graph(train, pseudo_intents=False)
    rules = context_rules(g)
    assert any(k.startswith("heard:") for r in rules for k in r.must)
    rep = ModelReplayer(g, rules)
    assert [p for _, p, _ in rep.teacher_forced(one("y", "yes", "sugar"))][-1] == "sugar"
    assert [p for _, p, _ in rep.teacher_forced(one("n", "no", "type"))][-1] == "type"
    # seen in one transcript only, leaving it out cannot show that it helps: not kept
    g = build_graph(train[1:], pseudo_intents=False)
    assert not any(k.startswith("heard:") for r in context_rules(g) for k in r.must)
