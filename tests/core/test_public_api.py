"""The curated public API of dmpl_core is pinned: changing it is a deliberate act."""

from __future__ import annotations

import dmpl_core

PUBLIC = [
    "DmplError",
    "DmplRuntimeError",
    "ExampleClassifier",
    "Issue",
    "Limits",
    "Nlu",
    "Program",
    "Session",
    "SessionEnded",
    "TextSyntaxError",
    "TranscriptError",
    "TranscriptProblem",
    "Turn",
    "ValidationError",
    "ValidationReport",
    "load_program",
    "normalize_text",
    "parse_json_text",
    "utility_of",
    "validate",
]


def test_all_is_pinned() -> None:
    assert sorted(dmpl_core.__all__) == sorted(PUBLIC)


def test_every_public_name_resolves() -> None:
    for name in dmpl_core.__all__:
        assert getattr(dmpl_core, name) is not None


def test_dmpl_core_imports_nothing_of_the_server() -> None:
    import subprocess
    import sys

    code = "import sys, dmpl_core, dmpl_core.cli; print(any(m == 'server' or m.startswith('server.') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
