"""The simulated users: deterministic per seed, noisy, in the transcript format, and a
load synthesis can learn from."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from dmpl_core import load_program
from dmpl_core.cli import simulate as simulate_cmd
from dmpl_core.cli._load import read_document
from dmpl_core.synthesis import Options, load_transcripts, synthesize
from dmpl_core.synthesis.simulate import Noise, input_names, simulate, simulate_one

STAR = Path(__file__).resolve().parents[2] / ".." / "shared" / "datasets" / "star-dev"


@pytest.fixture(scope="module")
def cake() -> object:
    return load_program(read_document("cake_vendor"))


def test_same_seed_same_set_and_index_independent(cake: object) -> None:
    a = [t.to_json() for t in simulate(cake, 4, seed=3)]
    b = [t.to_json() for t in simulate(cake, 4, seed=3)]
    assert a == b
    # conversation 2 does not depend on the ones before it
    assert simulate_one(cake, 2, seed=3).to_json() == a[2]
    assert [t.to_json() for t in simulate(cake, 4, seed=4)] != a


def test_users_speak_the_policys_words_and_the_policy_answers(cake: object) -> None:
    examples = {text for texts in cake.intents.values() for text in texts}  # type: ignore[attr-defined]
    for t in simulate(cake, 5, seed=0):
        users = [x for x in t.turns if x.speaker == "user"]
        assert users and all(x.text in examples and x.intent is None for x in users)
        assert t.turns[0].speaker == "system"
        # every user turn is followed by what the policy said to it (or the end)
        assert sum(1 for x in t.turns if x.speaker == "system" and x.labelled) > len(users) // 2


def test_noise_changes_the_conversations(cake: object) -> None:
    quiet = Noise(skip=0.0, change=0.0, labelled=True)
    noisy = Noise(skip=0.6, change=0.3, labelled=True)
    calm = [t for t in simulate(cake, 6, seed=1, noise=quiet)]
    wild = [t for t in simulate(cake, 6, seed=1, noise=noisy)]
    assert [t.to_json() for t in calm] != [t.to_json() for t in wild]
    # a change of mind says a sibling of an earlier intent ("statement.cake.layer" after
    # "statement.cake.sponge"); with this much noise at least one conversation has one
    def changed(t: object) -> bool:
        said = [x.intent for x in t.turns if x.speaker == "user" and x.intent]  # type: ignore[attr-defined]
        return any(b != a and b.rsplit(".", 1)[0] == a.rsplit(".", 1)[0]
                   for i, a in enumerate(said) for b in said[i + 1:])
    assert any(changed(t) for t in wild)


def test_input_names_reads_the_conditions() -> None:
    doc = {"main": {"@fork": [{"if": ["input", "`a.b`"], "@act": "x"},
                              {"if": ["&&", ["input", "`c`"], ["input"]], "@act": "y"}]}}
    assert input_names(doc) == {"a.b", "c"}


def test_cli_writes_loadable_transcripts_and_synthesis_learns(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser(prog="dmpl")
    simulate_cmd.register(parser.add_subparsers())
    args = parser.parse_args(["simulate", "cake_vendor", "-n", "6", "-o", str(tmp_path / "s"),
                              "--seed", "5", "--quiet"])
    assert args.func(args) == 0
    files = sorted((tmp_path / "s").glob("*.json"))
    assert len(files) == 6
    ts = load_transcripts([tmp_path / "s"])
    assert [t.id for t in ts] == [f"sim-5-{i:06d}" for i in range(6)]
    result = synthesize(ts, seed=0, options=Options(iterations=30, chains=1))
    assert result.report["rules"] > 0
    args = parser.parse_args(["simulate", "cake_vendor", "-n", "3", "-o", str(tmp_path / "j"),
                              "--jsonl", "--quiet"])
    assert args.func(args) == 0
    lines = (tmp_path / "j" / "simulated.jsonl").read_text().splitlines()
    assert len(lines) == 3 and json.loads(lines[0])["meta"]["source"] == "simulated"


def test_cli_rejects_bad_counts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    parser = argparse.ArgumentParser(prog="dmpl")
    simulate_cmd.register(parser.add_subparsers())
    args = parser.parse_args(["simulate", "cake_vendor", "-n", "0", "-o", str(tmp_path)])
    assert args.func(args) == 2
    assert "--conversations" in capsys.readouterr().err
    args = parser.parse_args(["simulate", "cake_vendor", "-n", "1", "-o", str(tmp_path),
                              "--patience", "-1"])
    assert args.func(args) == 2
    assert "--patience" in capsys.readouterr().err


@pytest.mark.skipif(not STAR.is_dir(), reason="the STAR dev subset is not present")
def test_a_policy_learned_from_star_talks_with_events() -> None:
    train = load_transcripts([STAR / "weather" / "train"])
    learned = load_program(synthesize(train, seed=0, options=Options(iterations=60)).document)
    ts = list(simulate(learned, 5, seed=0))
    kinds = {x.speaker for t in ts for x in t.turns}
    assert {"system", "user"} <= kinds
    real = {x.text for t in train for x in t.turns if x.speaker == "user"}
    users = [x.text for t in ts for x in t.turns if x.speaker == "user"]
    assert users and all(u in real for u in users)  # paraphrases from the transcripts' own turns


def _parrot(burst: int) -> object:
    """A policy that answers every intent it knows with the same act, ``burst`` times."""
    act = {"`intent`": "`inform`", "`text`": "`It is sunny.`"}
    names = ["ask", "where", "when", "day", "thanks"]
    body = {"@do": [{"@act": act}] * burst} if burst > 1 else {"@act": act}
    return load_program({"dmpl": "1.0", "intents": {n: [f"{n} words"] for n in names},
                         "main": {"@fork": [{"if": ["input", f"`{n}`"], **body} for n in names]}})


def test_a_policy_that_loops_ends_its_conversation() -> None:
    # the same act six times for one input: the user hangs up after it
    looping = _parrot(6)
    t = simulate_one(looping, 0, noise=Noise(labelled=True))
    assert t.meta["end"] == "repeated"
    assert [x.speaker for x in t.turns] == ["user"] + ["system"] * 6
    # without patience the same user talks on, to the turn limit
    endless = simulate_one(looping, 0, noise=Noise(labelled=True, patience=0))
    assert endless.meta["end"] == "turns"
    assert sum(1 for x in endless.turns if x.speaker == "system") == 6 * Noise().max_turns


def test_an_answer_repeated_after_each_user_turn_is_not_a_loop() -> None:
    # one act per input, the same each time: a re-asked question is a repair, and the user
    # answers on (bounded by the turn limit, not hung up on)
    t = simulate_one(_parrot(1), 0, noise=Noise(labelled=True))
    assert t.meta["end"] == "turns"
    assert [x.speaker for x in t.turns] == ["user", "system"] * Noise().max_turns


def test_patience_changes_no_conversation_without_a_loop(cake: object) -> None:
    default = [t.to_json() for t in simulate(cake, 8, seed=2)]
    never = [t.to_json() for t in simulate(cake, 8, seed=2, noise=Noise(patience=0))]
    assert [t["turns"] for t in default] == [t["turns"] for t in never]
    assert {t["meta"]["end"] for t in default} <= {"policy", "turns", "goodbye", "stuck"}
