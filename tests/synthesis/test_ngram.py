from __future__ import annotations

from pathlib import Path

from dmpl_core.synthesis.evaluate import evaluate
from dmpl_core.synthesis.ngram import USER, NGramModel, NGramReplayer, token
from dmpl_core.synthesis.transcripts import Transcript, Turn, load_transcripts


def _t(tid: str, spec: str) -> Transcript:
    turns = []
    for item in spec.split():
        who, _, intent = item.partition(":")
        speaker = {"s": "system", "u": "user", "e": "event"}[who]
        turns.append(Turn(speaker, intent or None, "x"))
    return Transcript(tid, tuple(turns))


def test_tokens() -> None:
    assert token(Turn("user", "answer.yes", "y")) == USER
    assert token(Turn("event", "query_success", None)) == "event:query_success"
    assert token(Turn("system", "custom", "free")) == "<system>"


def test_memorises_training_and_backs_off() -> None:
    train = [_t("a", "s:hi u s:ask u s:bye"), _t("b", "s:hi u s:ask u s:ask u s:bye")]
    model = NGramModel(train)
    assert model.predict_act([]) == "hi"
    assert model.predict_act(["hi", USER]) == "ask"
    # unseen context: backs off to shorter contexts
    assert model.predict_act(["zzz", USER]) == "ask"


def test_teacher_forced_and_free_run_on_training_data() -> None:
    t = _t("a", "s:hi u s:ask e:ok s:done u s:bye")
    rep = NGramReplayer(NGramModel([t]))
    report = evaluate(rep, [t])
    assert report["summary"]["accuracy"] == 1.0
    assert rep.free_run(t) == ["hi", "ask", "done", "bye"]
    assert report["summary"]["alignment"] == 1.0


def test_cake_vendor_baseline_is_imperfect_on_test(data_dir: Path) -> None:
    ts = load_transcripts([data_dir / "cake"])
    train, test = ts[:4], ts[4:]
    report = evaluate(NGramReplayer(NGramModel(train)), test)
    s = report["summary"]
    assert s["n_scored"] == sum(1 for t in test for x in t.turns if x.speaker == "system")
    assert 0.3 < s["accuracy"] < 1.0
