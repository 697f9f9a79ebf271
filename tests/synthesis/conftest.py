from __future__ import annotations

import sys
from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture
def data_dir() -> Path:
    return DATA


@pytest.fixture
def keep_confident_layer(monkeypatch: pytest.MonkeyPatch) -> None:
    """Synthesis keeps the confident layer whatever its training replay says (``_trusted``),
    for tests of how the layer is written and replayed."""
    module = sys.modules["dmpl_core.synthesis.synthesize"]
    monkeypatch.setattr(module, "_trusted", lambda graph, labelled, gain, sure, level,
                        context, searched: (context, sure))
