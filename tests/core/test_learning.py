"""Learned utility from preferences (semantics §6.4): ranking pursuit and its rules."""

from __future__ import annotations

import importlib.util
import json
import random
from collections.abc import Mapping
from typing import Any

import pytest

from dmpl_core.cli import main
from dmpl_core.errors import DmplError, DmplRuntimeError, ValidationError
from dmpl_core.learning import (
    LearnedUtility,
    learn_utility,
    preferences_from_trajectories,
    utility_of_rules,
)
from dmpl_core.learning._synthetic import RELEVANT, trajectories, true_utility

Pairs = list[tuple[Mapping[str, Any], Mapping[str, Any]]]

# --- pairs from trajectories -------------------------------------------------------------


def test_sparse_pairs_are_last_over_first() -> None:
    a, b, c = {"x": 1}, {"x": 2}, {"x": 3}
    pairs = preferences_from_trajectories([[a, b, c], [b], []])
    assert pairs == [(c, a)]


def test_dense_pairs_are_every_later_over_every_earlier() -> None:
    s = [{"x": k} for k in range(4)]
    pairs = preferences_from_trajectories([s], dense=True)
    assert len(pairs) == 6
    assert {(p["x"], q["x"]) for p, q in pairs} == {(j, i) for j in range(4) for i in range(j)}


@pytest.mark.parametrize(
    ("trajectories_", "pointer"),
    [({"x": 1}, ""), ([[{"x": 1}], "nope"], "/1"), ([[{"x": 1}, 3]], "/0/1")],
)
def test_malformed_trajectories_say_where(trajectories_: Any, pointer: str) -> None:
    with pytest.raises(ValidationError) as info:
        preferences_from_trajectories(trajectories_)
    assert info.value.issues[0].pointer == pointer


# --- evaluating rules as the runtime does (§6.1) ---------------------------------------------

RULES: list[dict[str, Any]] = [
    {"fluent": "x", "points": [[0, 0], [10, 5], [20, 1]]},
    {"fluent": "ok", "points": [[0, 0], [1, 2.5]]},
]


@pytest.mark.parametrize(
    ("situation", "expected"),
    [
        ({"x": 5, "ok": True}, 2.5 + 2.5),
        ({"x": 15, "ok": False}, 3.0),
        ({"x": -3}, 0.0),  # clamped to the first point
        ({"x": 99, "ok": 1}, 1.0 + 2.5),  # clamped to the last point
        ({"x": None}, 0.0),  # null adds nothing
        ({}, 0.0),  # missing adds nothing
        ({"x": 10.0, "ok": 0.4}, 5.0 + 1.0),
    ],
)
def test_utility_of_rules_interpolates_and_clamps(
    situation: dict[str, Any], expected: float
) -> None:
    assert utility_of_rules(RULES, situation) == pytest.approx(expected)


def test_single_point_rule_is_constant_when_present() -> None:
    rules = [{"fluent": "done", "points": [[1, 4]]}]
    assert utility_of_rules(rules, {"done": True}) == 4
    assert utility_of_rules(rules, {"done": False}) == 4
    assert utility_of_rules(rules, {}) == 0


def test_non_numeric_value_is_a_type_error() -> None:
    with pytest.raises(DmplRuntimeError) as info:
        utility_of_rules(RULES, {"x": "ten"})
    assert info.value.code == "type_error"
    assert info.value.pointer == "/0"


@pytest.mark.parametrize(
    ("points", "pointer"),
    [
        ([], "/0/points"),
        ([[0, 1], [0, 2]], "/0/points/1"),
        ([[0, 1], [5]], "/0/points/1"),
        ([[0, "a"]], "/0/points/0"),
        ("flat", "/0/points"),
    ],
)
def test_malformed_points_say_where(points: Any, pointer: str) -> None:
    with pytest.raises(ValidationError) as info:
        utility_of_rules([{"fluent": "x", "points": points}], {"x": 1})
    assert info.value.issues[0].pointer == pointer


def test_condition_rules_need_the_interpreter() -> None:
    with pytest.raises(ValidationError) as info:
        utility_of_rules([{"if": "x", "reward": 1}], {"x": True})
    assert info.value.issues[0].code == "unsupported_rule"


# --- recovering a known utility ---------------------------------------------------------------


@pytest.fixture(scope="module")
def recovered() -> tuple[LearnedUtility, Pairs]:
    rng = random.Random(7)
    train, held_out = trajectories(rng, 30), trajectories(rng, 30)
    learned = learn_utility(preferences_from_trajectories(train, dense=True))
    return learned, preferences_from_trajectories(held_out, dense=True)


def test_held_out_pairs_are_ranked_by_the_learned_utility(
    recovered: tuple[LearnedUtility, Pairs],
) -> None:
    learned, held_out = recovered
    strict = [(a, b) for a, b in held_out if true_utility(a) > true_utility(b)]
    ordered = sum(learned.utility(a) > learned.utility(b) for a, b in strict)
    assert len(strict) > 1000
    assert ordered / len(strict) >= 0.95


def test_pursuit_picks_the_relevant_fluents_first(
    recovered: tuple[LearnedUtility, Pairs],
) -> None:
    learned, _ = recovered
    assert set(learned.pursuit_order[:3]) == set(RELEVANT)
    assert [r["fluent"] for r in learned.rules] == learned.pursuit_order


def test_learned_shapes_follow_the_known_utility(
    recovered: tuple[LearnedUtility, Pairs],
) -> None:
    learned, _ = recovered
    rules = {r["fluent"]: r["points"] for r in learned.rules}
    concave = [u for _, u in rules["f03"]]
    assert concave == sorted(concave)  # increasing
    assert rules["f07"][1][1] > rules["f07"][0][1]  # true beats false
    peak = max(rules["f11"], key=lambda p: p[1])[0]
    assert 4 <= peak <= 8  # the true peak is at 6


def test_violations_curve_is_the_pursuit_as_data(
    recovered: tuple[LearnedUtility, Pairs],
) -> None:
    learned, _ = recovered
    curve = learned.violations
    assert curve[0] == {
        "fluents": 0,
        "added": None,
        "violated": learned.pairs,
        "pairs": learned.pairs,
        "fraction": 1.0,
        "candidates": {},
    }
    assert [v["added"] for v in curve[1:]] == learned.pursuit_order
    counts = [v["violated"] for v in curve]
    assert counts == sorted(counts, reverse=True) and len(set(counts)) == len(counts)
    for step in curve[1:]:
        assert step["violated"] == min(step["candidates"].values())


def test_reported_violations_are_those_of_the_written_rules() -> None:
    rng = random.Random(3)
    pairs = preferences_from_trajectories(trajectories(rng, 8), dense=True)
    learned = learn_utility(pairs)
    wrong = sum(learned.utility(a) <= learned.utility(b) for a, b in pairs)
    assert learned.violations[-1]["violated"] == wrong


def test_rules_are_plain_json_and_editable() -> None:
    rng = random.Random(5)
    pairs = preferences_from_trajectories(trajectories(rng, 6), dense=True)
    learned = learn_utility(pairs, max_fluents=2)
    assert len(learned.rules) == 2
    rules = json.loads(json.dumps(learned.rules))
    situation = pairs[0][0]
    assert utility_of_rules(rules, situation) == pytest.approx(learned.utility(situation))
    rules[0]["points"] = [[p[0], 0] for p in rules[0]["points"]]
    edited = utility_of_rules(rules, situation)
    only_second = utility_of_rules(rules[1:], situation)
    assert edited == pytest.approx(only_second)
    report = json.loads(json.dumps(learned.to_json()))
    assert report["pursuit_order"] == learned.pursuit_order
    assert report["settings"]["max_fluents"] == 2


def test_potentials_where_only_differences_matter_start_at_zero() -> None:
    pairs = [({"x": k + 1}, {"x": k}) for k in range(5)]
    learned = learn_utility(pairs)
    (rule,) = learned.rules
    values = [u for _, u in rule["points"]]
    assert min(values) == 0
    assert values == sorted(values)
    assert learned.violations[-1]["violated"] == 0


# --- partial situations, candidates, limits ---------------------------------------------------


def test_absent_fluent_adds_nothing_so_presence_can_be_preferred() -> None:
    learned = learn_utility([({"done": True}, {}), ({"done": True, "n": 2}, {"n": 1})])
    assert "done" in learned.pursuit_order
    assert learned.utility({"done": True}) > learned.utility({})
    assert learned.violations[-1]["violated"] == 0


def test_candidate_fluents_restrict_the_dictionary() -> None:
    pairs = [({"a": k + 1, "b": k + 1}, {"a": k, "b": k}) for k in range(4)]
    learned = learn_utility(pairs, candidate_fluents=["b", "zzz"])
    assert learned.pursuit_order == ["b"]
    assert any(w.code == "unknown_fluent" and "zzz" in w.message for w in learned.warnings)


def test_max_fluents_caps_the_pursuit() -> None:
    rng = random.Random(11)
    pairs = preferences_from_trajectories(trajectories(rng, 10), dense=True)
    assert len(learn_utility(pairs, max_fluents=1).pursuit_order) == 1
    assert learn_utility(pairs, max_fluents=0).rules == []


def test_base_utility_is_learned_on_top_of() -> None:
    pairs = [({"a": 1, "b": 0}, {"a": 0, "b": 1}), ({"a": 1, "b": 1}, {"a": 0, "b": 0})]
    learned = learn_utility(pairs, base_utility=lambda s: 10.0 * s["a"])
    assert learned.rules == []
    assert learned.violations == [
        {"fluents": 0, "added": None, "violated": 0, "pairs": 2, "fraction": 0.0, "candidates": {}}
    ]


def test_too_many_pairs_are_sampled_with_the_seed() -> None:
    rng = random.Random(2)
    pairs = preferences_from_trajectories(trajectories(rng, 4), dense=True)
    first = learn_utility(pairs, max_pairs=50, seed=1)
    again = learn_utility(pairs, max_pairs=50, seed=1)
    assert first.pairs == 50
    assert first.rules == again.rules
    assert any(w.code == "subsampled_pairs" for w in first.warnings)


def test_many_pairs_are_screened_on_a_sample_and_fitted_on_all() -> None:
    rng = random.Random(9)
    pairs = preferences_from_trajectories(trajectories(rng, 10), dense=True)
    learned = learn_utility(pairs, screen_pairs=100)
    steps = learned.violations[1:]
    assert steps and all(step["screened_pairs"] == 100 for step in steps)
    assert all(sum(step["candidates"].values()) <= 100 * len(step["candidates"]) for step in steps)
    wrong = sum(learned.utility(a) <= learned.utility(b) for a, b in pairs)
    assert steps[-1]["violated"] == wrong and steps[-1]["pairs"] == len(pairs)


def test_document_form_pairs_are_accepted() -> None:
    prefs = [{"prefer": {"x": 2}, "over": {"x": 1}}, {"prefer": {"x": 1}, "over": {"x": "a"}}]
    learned = learn_utility(prefs)
    assert learned.pursuit_order == []
    (warning,) = [w for w in learned.warnings if w.code == "non_numeric_fluent"]
    assert warning.pointer == "/1/over/x"


# --- bad input --------------------------------------------------------------------------------


def test_empty_preferences_are_an_error() -> None:
    with pytest.raises(ValidationError) as info:
        learn_utility([])
    assert info.value.issues[0].code == "no_preferences"


@pytest.mark.parametrize(
    ("preferences", "pointer"),
    [([({"x": 1}, 5)], "/0/1"), ([({"x": 1},)], "/0"), ([({1: 2}, {"x": 1})], "/0/0")],
)
def test_malformed_pairs_say_where(preferences: Any, pointer: str) -> None:
    with pytest.raises(ValidationError) as info:
        learn_utility(preferences)
    assert info.value.issues[0].pointer == pointer


@pytest.mark.parametrize(
    "settings",
    [{"knots": 1}, {"smoothness": -1.0}, {"c": 0.0}, {"min_gain": 1.5}, {"max_fluents": -2}],
)
def test_bad_settings_are_errors(settings: dict[str, Any]) -> None:
    with pytest.raises(ValidationError):
        learn_utility([({"x": 1}, {"x": 0})], **settings)


def test_contradictory_preferences_are_reported_and_the_best_utility_kept() -> None:
    a, b = {"x": 2, "y": 0}, {"x": 1, "y": 1}
    consistent = [({"x": k + 1, "y": 0}, {"x": k, "y": 0}) for k in range(4)]
    learned = learn_utility([(a, b), (b, a), *consistent])
    codes = {w.code for w in learned.warnings}
    assert "contradictory_preferences" in codes
    assert "violated_preferences" in codes
    assert learned.violations[-1]["violated"] == 1  # one of the two must lose; no more
    assert learned.rules


def test_cyclic_preferences_are_reported() -> None:
    a, b, c = {"x": 1}, {"x": 2}, {"x": 3}
    learned = learn_utility([(a, b), (b, c), (c, a)])
    (cycle,) = [w for w in learned.warnings if w.code == "cyclic_preferences"]
    assert "3 situations" in cycle.message and cycle.severity == "warning"
    assert learned.violations[-1]["violated"] >= 1


def test_constant_and_non_numeric_fluents_are_left_out_with_warnings() -> None:
    pairs = [
        ({"x": 2, "same": 1, "name": "bob"}, {"x": 1, "same": 1, "name": "al"}),
        ({"x": 3, "same": 1, "name": "cy"}, {"x": 2, "same": 1, "name": ["d"]}),
    ]
    learned = learn_utility(pairs)
    assert learned.pursuit_order == ["x"]
    by_code = {w.code: w for w in learned.warnings}
    assert "'same'" in by_code["constant_fluent"].message
    assert by_code["non_numeric_fluent"].pointer == "/0/0/name"


def test_indistinguishable_pairs_are_reported() -> None:
    learned = learn_utility([({"x": 1, "s": "a"}, {"x": 1, "s": "b"}), ({"x": 2}, {"x": 1})])
    (warning,) = [w for w in learned.warnings if w.code == "indistinguishable_pair"]
    assert warning.pointer == "/0/0"


def test_no_usable_fluent_gives_an_empty_utility_and_a_warning() -> None:
    learned = learn_utility([({"s": "a"}, {"s": "b"})])
    assert learned.rules == [] and learned.pursuit_order == []
    assert {"non_numeric_fluent", "no_usable_fluents"} <= {w.code for w in learned.warnings}
    assert learned.violations[-1]["violated"] == 1


# --- the plot --------------------------------------------------------------------------------


def test_plot_writes_a_png_or_says_matplotlib_is_missing(tmp_path: Any) -> None:
    learned = learn_utility([({"x": 2}, {"x": 1}), ({"x": 3}, {"x": 1})])
    target = tmp_path / "curve.png"
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        with pytest.raises(DmplError, match="matplotlib"):
            learned.plot(str(target))
        return
    learned.plot(str(target))
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- the CLI ----------------------------------------------------------------------------------


def _cli(*argv: str) -> int:
    return main(["learn-utility", *argv])


DOC: dict[str, Any] = {
    "dmpl": "1.0",
    "fluents": {"known_flavor": False, "questions": 0},
    "utility": [{"fluent": "questions", "points": [[0, 0], [5, -1]]}],
    "preferences": [
        {
            "prefer": {"known_flavor": True, "questions": 1},
            "over": {"known_flavor": False, "questions": 0},
        },
        {
            "prefer": {"known_flavor": True, "questions": 3},
            "over": {"known_flavor": False, "questions": 1},
        },
    ],
    "main": {"@act": "`hello`"},
}


def test_cli_appends_learned_rules_and_reports(tmp_path: Any, capsys: Any) -> None:
    doc, out, report = tmp_path / "doc.json", tmp_path / "out.json", tmp_path / "report.json"
    doc.write_text(json.dumps(DOC))
    code = _cli(str(doc), "-o", str(out), "--report", str(report))
    assert code == 0
    written = json.loads(out.read_text())
    assert written["utility"][0] == DOC["utility"][0]
    learned = written["utility"][1:]
    assert [r["fluent"] for r in learned] == ["known_flavor"]
    assert {k: v for k, v in written.items() if k != "utility"} == {
        k: v for k, v in DOC.items() if k != "utility"
    }
    # The learned rules add to the document's own: together they order every preference.
    for pref in DOC["preferences"]:
        assert utility_of_rules(written["utility"], pref["prefer"]) > utility_of_rules(
            written["utility"], pref["over"]
        )
    assert json.loads(report.read_text())["pursuit_order"] == ["known_flavor"]
    printed = capsys.readouterr().out
    assert "pursuit order: known_flavor" in printed and "violated" in printed


def test_cli_learns_from_trajectories(tmp_path: Any, capsys: Any) -> None:
    doc, traj, out = tmp_path / "doc.json", tmp_path / "traj.json", tmp_path / "out.json"
    doc.write_text(json.dumps({"dmpl": "1.0", "main": {"@act": "`hi`"}}))
    rng = random.Random(4)
    traj.write_text(json.dumps(trajectories(rng, 12)))
    assert _cli(str(doc), "--trajectories", str(traj), "--dense", "-o", str(out)) == 0
    rules = json.loads(out.read_text())["utility"]
    assert rules and rules[0]["fluent"] in RELEVANT
    assert "pursuit order: " + rules[0]["fluent"] in capsys.readouterr().out


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{not json", "doc.json:1:2: not JSON"),
        ('{"main": {"@act": "`x`"}}', "not a policy document"),
        ('{"dmpl": "1.0", "main": {"@act": "`x`"}}', "nothing to learn from"),
        (
            '{"dmpl": "1.0", "preferences": [{"prefer": {}}], "main": {"@act": "`x`"}}',
            "/preferences/0",
        ),
    ],
)
def test_cli_bad_documents_are_clear_errors(
    tmp_path: Any, capsys: Any, content: str, message: str
) -> None:
    doc, out = tmp_path / "doc.json", tmp_path / "out.json"
    doc.write_text(content)
    assert _cli(str(doc), "-o", str(out)) == 1
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_cli_bad_trajectories_point_into_the_file(tmp_path: Any, capsys: Any) -> None:
    doc, traj, out = tmp_path / "doc.json", tmp_path / "traj.json", tmp_path / "out.json"
    doc.write_text(json.dumps({"dmpl": "1.0", "main": {"@act": "`hi`"}}))
    traj.write_text(json.dumps([[{"x": 1}, {"x": 2}], [{"x": 1}, "oops"]]))
    assert _cli(str(doc), "--trajectories", str(traj), "-o", str(out)) == 1
    assert "traj.json#/1/1" in capsys.readouterr().err


def test_cli_warnings_go_to_stderr(tmp_path: Any, capsys: Any) -> None:
    doc, out = tmp_path / "doc.json", tmp_path / "out.json"
    prefs = [
        {"prefer": {"x": 2, "name": "a"}, "over": {"x": 1, "name": "b"}},
        {"prefer": {"x": 1, "name": "b"}, "over": {"x": 2, "name": "a"}},
    ]
    doc.write_text(json.dumps({"dmpl": "1.0", "preferences": prefs, "main": {"@act": "`hi`"}}))
    assert _cli(str(doc), "-o", str(out)) == 0
    err = capsys.readouterr().err
    assert "warning: /preferences/0/prefer/name:" in err
    assert "prefer two situations over each other" in err


def test_cli_plot_writes_a_png_or_fails_before_writing(tmp_path: Any, capsys: Any) -> None:
    doc, out, png = tmp_path / "doc.json", tmp_path / "out.json", tmp_path / "curve.png"
    doc.write_text(json.dumps(DOC))
    code = _cli(str(doc), "-o", str(out), "--plot", str(png))
    if importlib.util.find_spec("matplotlib") is None:
        assert code == 1 and not out.exists()
        assert "matplotlib" in capsys.readouterr().err
    else:
        assert code == 0
        assert png.read_bytes()[:4] == b"\x89PNG"


# --- against the interpreter ---------------------------------------------------------------


@pytest.mark.parametrize(("cake_first", "result"), [(True, [1, False]), (False, [0, True])])
def test_planning_follows_the_learned_utility(cake_first: bool, result: list[Any]) -> None:
    from dmpl_core import Session, load_program

    nothing, cake, greeted = (
        {"cake": 0, "greeted": False},
        {"cake": 1, "greeted": False},
        {"cake": 0, "greeted": True},
    )
    best, second = (cake, greeted) if cake_first else (greeted, cake)
    learned = learn_utility([(cake, nothing), (greeted, nothing), (best, second)])
    assert learned.violations[-1]["violated"] == 0
    doc = {
        "dmpl": "1.0",
        "fluents": nothing,
        "utility": learned.rules,
        "main": {
            "@do": [
                {
                    "@fork": [{"@set": "`cake`", "val": 1}, {"@set": "`greeted`", "val": True}],
                    "scheme": {"depth": 1},
                },
                {"@pop": ["", "cake", "greeted"]},
            ]
        },
    }
    turn = Session(load_program(doc), seed=0).start()
    assert [e["result"] for e in turn.events if e["type"] == "end"] == [result]


def test_cli_output_is_a_valid_document(tmp_path: Any) -> None:
    from dmpl_core import validate

    doc, traj, out = tmp_path / "doc.json", tmp_path / "traj.json", tmp_path / "out.json"
    doc.write_text(json.dumps(DOC))
    traj.write_text(json.dumps([[{"questions": 0}, {"questions": 2, "known_flavor": True}]]))
    assert _cli(str(doc), "--trajectories", str(traj), "-o", str(out)) == 0
    report = validate(json.loads(out.read_text()))
    assert report.valid, report.to_json()


def test_cli_rejects_an_invalid_document_with_its_pointer(tmp_path: Any, capsys: Any) -> None:
    doc, out = tmp_path / "doc.json", tmp_path / "out.json"
    doc.write_text(json.dumps({**DOC, "main": {"@akt": "`hi`"}}))
    assert _cli(str(doc), "-o", str(out)) == 1
    assert "error: /main:" in capsys.readouterr().err
    assert not out.exists()


def _runtime_utility(rules: list[dict[str, Any]], situation: Mapping[str, Any]) -> float:
    """The interpreter's utility of ``situation``, read from the plan trace of a fork."""
    from dmpl_core import Session, load_program

    doc = {
        "dmpl": "1.0",
        "fluents": dict(situation),
        "utility": rules,
        "main": {"@do": [{"@fork": [{"@act": "`a`"}], "scheme": {"depth": 1}}, {"@pop": 0}]},
    }
    turn = Session(load_program(doc), seed=0).start()
    (plan,) = [t for t in turn.trace if t["type"] == "plan"]
    value: float = plan["utility_now"]
    return value


def test_the_interpreter_evaluates_learned_rules_the_same_way() -> None:
    rng = random.Random(13)
    learned = learn_utility(preferences_from_trajectories(trajectories(rng, 8), dense=True))
    assert learned.rules
    situations: list[dict[str, Any]] = [s for t in trajectories(rng, 3) for s in t]
    situations += [{**situations[0], "f03": 99.0, "f11": -5}, {"f07": None}, {}]
    for situation in situations:
        assert _runtime_utility(learned.rules, situation) == pytest.approx(
            utility_of_rules(learned.rules, situation), abs=1e-9
        )


def test_cli_learns_on_top_of_condition_rules(tmp_path: Any, capsys: Any) -> None:
    import dmpl_core

    doc, out = tmp_path / "doc.json", tmp_path / "out.json"
    prefs = [
        {"prefer": {"paid": True, "n": 1}, "over": {"paid": False, "n": 0}},
        {"prefer": {"paid": False, "n": 3}, "over": {"paid": True, "n": 0}},
    ]
    doc.write_text(
        json.dumps(
            {
                "dmpl": "1.0",
                "fluents": {"paid": False, "n": 0},
                "utility": [{"if": "paid", "reward": 2}],
                "preferences": prefs,
                "main": {"@act": "`hi`"},
            }
        )
    )
    code = _cli(str(doc), "-o", str(out))
    if not hasattr(dmpl_core, "utility_of"):
        assert code == 1 and "utility_of" in capsys.readouterr().err
        return
    assert code == 0
    written = json.loads(out.read_text())
    program = dmpl_core.load_program(written)
    for pref in prefs:
        better = dmpl_core.utility_of(program, pref["prefer"])
        assert better > dmpl_core.utility_of(program, pref["over"])
