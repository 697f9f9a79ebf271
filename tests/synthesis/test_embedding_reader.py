"""Synthesis with the sentence-embedding reader (``nlu_embedding``): its document validates,
asks for the reader, and its interpreter reads user turns as the executor does."""

from __future__ import annotations

from pathlib import Path

from dmpl_core import load_program, validate
from dmpl_core.synthesis import (
    ModelReplayer,
    Options,
    PolicyReplayer,
    evaluate,
    load_transcripts,
    synthesize,
)


def test_synthesis_with_embeddings_validates_and_replays(data_dir: Path) -> None:
    root = data_dir / "star"
    train = load_transcripts([root / "train"])[:4]
    test = load_transcripts([root / "test"])
    s = synthesize(train, seed=1, options=Options(iterations=200, chains=1), nlu_embedding=0.75)
    assert validate(s.document).valid
    assert s.document["nlu"]["embedding"] == 0.75
    assert s.report["nlu_embedding"] == 0.75
    program = load_program(s.document)
    assert program.classifier.embedding_weight == 0.75
    real = evaluate(PolicyReplayer(program), test)["summary"]
    model = evaluate(ModelReplayer(s.graph, s.rules, program.classifier), test)["summary"]
    assert real["accuracy"] == model["accuracy"]
