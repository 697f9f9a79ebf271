"""The `dmpl validate` and `dmpl chat` commands, run as a user runs them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def dmpl(*args: str, stdin: str = "") -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dmpl_core.cli", *args], input=stdin,
                          capture_output=True, text=True, check=False, timeout=120)


def test_validate_reports_errors_with_pointers_and_suggestions(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"dmpl": "1.0", "main": {"@fork": [{"@akt": "`hi`"}]}}))
    out = dmpl("validate", str(bad))
    assert out.returncode == 1
    assert "error /main/@fork/0:" in out.stdout and "@act" in out.stdout


def test_validate_passes_warnings_through_without_failing(tmp_path: Path) -> None:
    warn = tmp_path / "warn.json"
    warn.write_text(json.dumps({"@do": [{"@act": "Hello there"}, {"await": ["input"], "@pop": None}]}))
    out = dmpl("validate", str(warn), "--json")
    assert out.returncode == 0
    report = json.loads(out.stdout)
    assert report["valid"] is True
    assert any(w["code"] == "probably_literal" for w in report["warnings"])


def test_validate_malformed_json_says_line_and_column(tmp_path: Path) -> None:
    broken = tmp_path / "broken.json"
    broken.write_text('{"dmpl": "1.0",\n  "main": {"@act": }\n}')
    out = dmpl("validate", str(broken))
    assert out.returncode == 1
    assert "line 2" in out.stdout


def test_chat_shows_acts_vars_and_trace() -> None:
    out = dmpl("chat", "examples/cake_vendor.json", stdin="/vars\n/trace\nhello\n/quit\n")
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("bot> ") >= 1
    assert '"greeted": true' in out.stdout
    assert "[plan at /main" in out.stdout


def test_chat_and_validate_accept_text_syntax_and_bundled_names() -> None:
    out = dmpl("chat", "lcm.dmpl", stdin="")
    assert out.returncode == 0, out.stderr
    assert "ended with 24" in out.stdout
    assert dmpl("validate", "planet_trivia").returncode == 0
    missing = dmpl("validate", "no_such_policy")
    assert missing.returncode == 1 and "cake_vendor" in missing.stderr


def test_chat_sends_a_backend_event(tmp_path: Path) -> None:
    policy = tmp_path / "p.json"
    policy.write_text(json.dumps({"dmpl": "1.0", "intents": {"yes": ["yes"]}, "main": {"@fork": [
        {"if": ["input", "`query_success`"], "@act": "`found it`"},
        {"if": ["input"], "@act": ["+", "`text: `", ["to_str", ["get", "`text`", "_input"]]]}]}}))
    out = dmpl("chat", str(policy), stdin="/event query_success\n/quit\n")
    assert out.returncode == 0, out.stderr
    assert "found it" in out.stdout and "text:" not in out.stdout


def test_a_command_whose_dependencies_are_missing_says_so_only_when_asked(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """The library alone (installed without the service's dependencies): other commands run
    quietly, and ``dmpl serve`` says why it cannot."""
    import dmpl_core.cli as cli

    class Broken:
        name = "serve"

        def load(self) -> object:
            raise ModuleNotFoundError("No module named 'pydantic'")

    monkeypatch.setattr(cli, "entry_points", lambda group: [Broken()])
    assert cli.main(["validate", str(ROOT / "examples" / "gcd.json")]) == 0
    said = capsys.readouterr()
    assert "unavailable" not in said.err and "0 error(s)" in said.out
    assert cli.main(["serve", "--port", "1"]) == 2
    assert capsys.readouterr().err == (
        "dmpl: the 'serve' command is unavailable: No module named 'pydantic'\n")
