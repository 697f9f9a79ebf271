"""Every conformance case (the shared corpus, copied here) passes, through the library and the CLI."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from dmpl_core.conformance import run_case, run_file

CASES = sorted(Path(__file__).with_name("conformance").glob("*.json"))


def test_the_corpus_is_here() -> None:
    assert len(CASES) >= 40


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_case_passes(path: Path) -> None:
    results = run_file(path)
    assert results
    failures = [f"{r.name}: {f}" for r in results for f in r.failures]
    assert not failures, "\n".join(failures)


def test_a_wrong_expectation_fails_with_a_readable_diff() -> None:
    case = json.loads((CASES[0].parent / "do-sequence.json").read_text())
    case["steps"][0]["acts"] = ["hello", "mars"]
    result = run_case(case)
    assert not result.passed
    assert "acts" in result.failures[0]
    assert '"mars"' in result.failures[0] and '"world"' in result.failures[0]


def test_cli_exit_codes(tmp_path: Path) -> None:
    ok = subprocess.run(
        [sys.executable, "-m", "dmpl_core.cli", "conformance", str(CASES[0])],
        capture_output=True, text=True, check=False,
    )
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert ok.stdout.startswith("PASS")
    bad = json.loads((CASES[0].parent / "pop-main-ends.json").read_text())
    bad["steps"][0]["result"] = "something else"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    out = subprocess.run(
        [sys.executable, "-m", "dmpl_core.cli", "conformance", str(path), "--json"],
        capture_output=True, text=True, check=False,
    )
    assert out.returncode == 1
    report = json.loads(out.stdout)
    assert report[0]["passed"] is False and "result" in report[0]["failures"][0]
