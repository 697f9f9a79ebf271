"""The classifier threshold synthesis chooses (leave one out) and writes into the document."""

from __future__ import annotations

from pathlib import Path

import pytest

from dmpl_core.errors import DmplError
from dmpl_core.nlu import DEFAULT_THRESHOLD
from dmpl_core.program import load_program
from dmpl_core.synthesis import Options, load_transcripts, synthesize
from dmpl_core.synthesis._backoff import Context, loo_hits
from dmpl_core.synthesis._log import read_log
from dmpl_core.synthesis._model import USER
from dmpl_core.synthesis._reading import THRESHOLDS, kept, readings, relabelled, unlabelled_rows
from dmpl_core.synthesis.andor import build_graph
from dmpl_core.synthesis.transcripts import Transcript
from dmpl_core.validation import validate

from ._paths import per_transcript

FAST = Options(iterations=60, chains=1)


def _star(data_dir: Path) -> list[Transcript]:
    return load_transcripts([data_dir / "star" / "train"])


def test_the_synthesized_document_carries_a_chosen_threshold_and_validates(
        data_dir: Path) -> None:
    s = synthesize(_star(data_dir), seed=0, options=FAST)
    threshold = s.document["nlu"]["threshold"]
    assert threshold in THRESHOLDS and 0.0 <= threshold <= 1.0
    assert s.report["nlu_threshold"] == threshold
    hits = s.report["threshold_hits"]
    assert set(hits) == {f"{t:g}" for t in THRESHOLDS}
    assert hits[f"{threshold:g}"] == max(hits.values())  # the choice is the best one
    assert validate(s.document).valid
    assert load_program(s.document).classifier.threshold == threshold
    assert list(s.document).index("nlu") == list(s.document).index("intents") + 1


def test_the_choice_is_deterministic_and_does_not_depend_on_the_seed(data_dir: Path) -> None:
    train = _star(data_dir)
    a = synthesize(train, seed=4, options=FAST)
    b = synthesize(train, seed=4, options=FAST)
    c = synthesize(train, seed=5, options=FAST)
    assert a.document == b.document
    assert a.report["threshold_hits"] == b.report["threshold_hits"] == c.report["threshold_hits"]
    assert a.document["nlu"] == c.document["nlu"]


def test_a_given_threshold_is_written_and_read_with(data_dir: Path) -> None:
    train = _star(data_dir)
    s = synthesize(train, seed=0, options=FAST, nlu_threshold=0.45)
    assert s.document["nlu"] == {"threshold": 0.45}
    assert s.report["threshold_hits"] == {}
    read = [r for rows in readings(unlabelled_rows(train)) for r in rows]
    unread = [sum(kept(r, x) is None for r in read) for x in (0.15, 0.45)]
    assert unread[0] < unread[1]  # a stricter NLU leaves more turns unread


@pytest.mark.parametrize("bad", [1.5, -0.1, True, "0.3"])
def test_a_given_threshold_outside_0_to_1_is_refused(data_dir: Path, bad: object) -> None:
    with pytest.raises(DmplError, match="from 0 to 1"):
        synthesize(_star(data_dir), seed=0, options=FAST, nlu_threshold=bad)  # type: ignore[arg-type]


def test_the_chosen_reading_is_the_one_the_search_sees(data_dir: Path) -> None:
    train = _star(data_dir)
    log = read_log(train)
    per = unlabelled_rows(train)
    read = [relabelled(t, rows, r, log.threshold)
            for t, rows, r in zip(train, per, readings(per), strict=True)]
    assert per_transcript(log.graph) == per_transcript(build_graph(read, pseudo_intents=False))


def test_labelled_transcripts_keep_the_default(data_dir: Path) -> None:
    cake = load_transcripts([data_dir / "cake"])[:4]
    s = synthesize(cake, seed=0, options=FAST)
    assert s.document["nlu"] == {"threshold": DEFAULT_THRESHOLD}
    assert s.report["threshold_hits"] == {}


def _step(last: int, label: str | None, pattern: int) -> Context:
    return Context(None, last, USER, label, pattern)


def test_loo_hits_counts_the_back_off_predictions_by_hand() -> None:
    # After pattern 0 the user says "a" once (then pattern 1) and "b" twice (then 2).
    labelled = [[_step(0, "a", 1)], [_step(0, "b", 2)], [_step(0, "b", 2)]]
    # Read right: the lone "a" is seen nowhere else and backs off to (last_act, user turn),
    # whose majority elsewhere is 2 (wrong); each "b" finds the other "b" (right). 2 of 3.
    assert loo_hits(labelled, labelled) == 2
    # The second turn misread as "a": the others' "a" says 1 (wrong). 1 of 3.
    misread = [[_step(0, "a", 1)], [_step(0, "a", 2)], [_step(0, "b", 2)]]
    assert loo_hits(misread, labelled) == 1
    # The second turn unread: no other unread turn, and the back-off elsewhere is a tie of 1
    # and 2, which goes to 1 (wrong). 1 of 3.
    unread = [[_step(0, "a", 1)], [_step(0, None, 2)], [_step(0, "b", 2)]]
    assert loo_hits(unread, labelled) == 1
    # Every turn unread: the other transcripts' unread turns say 2, 1 (a tie) and 1. 0 of 3.
    blind = [[_step(0, None, 1)], [_step(0, None, 2)], [_step(0, None, 2)]]
    assert loo_hits(blind, labelled) == 0
    # A label the decision list's own check drops is not used: two of three "b" turns read as
    # "a" make (after 0, "a") predict worse than the back-off, so the policy has no such rule,
    # and those turns back off to (last_act, user turn), which says 2. 3 of 4 (with the "a"
    # rule it would be 1 of 4).
    four = [[_step(0, "a", 1)], [_step(0, "b", 2)], [_step(0, "b", 2)], [_step(0, "b", 2)]]
    dragged = [[_step(0, "a", 1)], [_step(0, "a", 2)], [_step(0, "a", 2)], [_step(0, "b", 2)]]
    assert loo_hits(dragged, four) == 3
