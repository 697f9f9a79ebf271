"""A chat server reads with the embedding NLU only when configured (DMPL_NLU_EMBEDDINGS)."""

from __future__ import annotations

from pathlib import Path

from dmpl_core import nlu
from server.app import create_app
from server.settings import Settings


def test_off_unless_configured(tmp_path: Path) -> None:
    before = nlu._embeddings_allowed
    url = f"sqlite:///{tmp_path / 'db.sqlite'}"
    try:
        create_app(Settings(database_url=url))
        assert nlu.embeddings_allowed() is False  # even with the model installed
        create_app(Settings(database_url=url, nlu_embeddings=True))
        assert nlu.embeddings_allowed() is True
    finally:
        nlu.allow_embeddings(before)
