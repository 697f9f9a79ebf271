"""The emitted document run by the real interpreter behaves like the learned program."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dmpl_core.synthesis import (
    ModelReplayer,
    Options,
    PolicyReplayer,
    evaluate,
    load_transcripts,
    synthesize,
)
from dmpl_core.synthesis._model import SURE

dmpl_core = pytest.importorskip("dmpl_core")
if not hasattr(dmpl_core, "Session"):
    pytest.skip("interpreter not available", allow_module_level=True)


@pytest.mark.parametrize("folder", ["cake", "star"])
@pytest.mark.usefixtures("keep_confident_layer")  # the interpreter's `_confidence` is tested
def test_document_replays_like_the_model(data_dir: Path, folder: str) -> None:
    from dmpl_core import load_program, validate

    root = data_dir / folder
    train = load_transcripts([root / "train"] if folder == "star" else [root])[:4]
    test = load_transcripts([root / "test"]) if folder == "star" else train
    s = synthesize(train, seed=1, options=Options(iterations=200, chains=1))
    assert validate(s.document).valid
    if folder == "star":  # the history fluents are in play, and confident readings
        assert {"last_act", "prev_act", "last_input"} <= set(s.document["fluents"])
        assert s.report["nlu_sure"] == 0.6 and any(SURE in r.must for r in s.rules)
        assert '[">=","_confidence",0.6]' in json.dumps(s.document, separators=(",", ":"))
    else:  # every user turn is labelled: no reading to trust
        assert s.report["nlu_sure"] is None and not any(SURE in r.must for r in s.rules)
    real = PolicyReplayer(load_program(s.document))
    model = ModelReplayer(s.graph, s.rules, load_program(s.document).classifier)
    for data in (train, test):
        a, b = evaluate(real, data), evaluate(model, data)
        assert [e["free_run"] for e in a["transcripts"]] == [e["free_run"] for e in b["transcripts"]]
        assert a["summary"] == b["summary"]


def test_teacher_forcing_on_a_hand_written_policy() -> None:
    from dmpl_core import load_program
    from dmpl_core.synthesis.transcripts import Transcript, Turn

    program = load_program({"@do": [
        {"@act": "`hello`"},
        {"await": ["input"], "@fork": [
            {"if": ["input", "`yes`"], "@act": {"`intent`": "`great`", "`text`": "`Great!`"}},
            {"@act": "`sorry`"},
        ]},
    ]})
    t = Transcript("h", (Turn("system", "hello", None), Turn("user", "yes", "yes"),
                         Turn("system", "great", None), Turn("user", None, "no"),
                         Turn("system", "great", None)))
    rep = PolicyReplayer(program)
    preds = rep.teacher_forced(t)
    # after "no" the policy says "sorry" then "hello" again: "sorry" is its prediction
    assert [(i, p) for i, p, _ in preds] == [(0, "hello"), (2, "great"), (4, "sorry")]
    assert rep.free_run(t) == ["hello", "great", "hello", "sorry", "hello"]


def test_confident_readings_are_trusted_only_when_asked(data_dir: Path) -> None:
    """``nlu_sure=None`` is the list as it was before; a bad level is refused."""
    from dmpl_core import load_program
    from dmpl_core.errors import DmplError

    root = data_dir / "star"
    train = load_transcripts([root / "train"])[:4]
    test = load_transcripts([root / "test"])
    opts = Options(iterations=200, chains=1)
    off = synthesize(train, seed=1, options=opts, nlu_sure=None)
    on = synthesize(train, seed=1, options=opts)
    assert off.report["nlu_sure"] is None and not any(SURE in r.must for r in off.rules)
    assert [r for r in on.rules if SURE not in r.must] == off.rules  # only layer 0 is new
    # its own training transcripts replay as before: their texts are examples, read as such
    a = evaluate(PolicyReplayer(load_program(on.document)), train)["summary"]
    b = evaluate(PolicyReplayer(load_program(off.document)), train)["summary"]
    assert a["accuracy"] >= b["accuracy"]
    for data in (train, test):
        real = evaluate(PolicyReplayer(load_program(on.document)), data)
        model = evaluate(ModelReplayer(on.graph, on.rules, load_program(on.document).classifier),
                         data)
        assert real["summary"] == model["summary"]
    with pytest.raises(DmplError, match="confidence"):
        synthesize(train, nlu_sure=1.5)
