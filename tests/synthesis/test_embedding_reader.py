"""Synthesis with the sentence-embedding reader (``nlu_embedding``): its document validates,
asks for the reader, and its interpreter reads user turns as the executor does."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from dmpl_core import load_program, nlu, validate
from dmpl_core.synthesis import (
    ModelReplayer,
    Options,
    PolicyReplayer,
    evaluate,
    load_transcripts,
    synthesize,
)


@pytest.fixture
def embeddings_allowed() -> Iterator[None]:
    """Embeddings allowed for this test, whatever a server app built earlier in the process
    chose (``create_app`` sets the process's choice), and that choice restored after."""
    before = nlu._embeddings_allowed
    nlu.allow_embeddings(True)
    yield
    nlu.allow_embeddings(before)


@pytest.mark.usefixtures("embeddings_allowed")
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
