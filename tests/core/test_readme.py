"""The README as a newcomer follows it: its commands exist, and its first policy says what the
README shows and ends."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")
DMPL = str(Path(sys.executable).parent / "dmpl")


def _block(after_heading: str, lang: str) -> str:
    section = README[README.index(after_heading):]
    m = re.search(rf"```{lang}\n(.*?)```", section, re.S)
    assert m, f"no ```{lang} block after {after_heading!r}"
    return m.group(1)


def _commands() -> list[str]:
    block = _block("## The `dmpl` command", "sh")
    return sorted({line.split()[1] for line in block.splitlines() if line.startswith("dmpl ")})


@pytest.mark.parametrize("command", _commands())
def test_each_listed_command_exists(command: str) -> None:
    done = subprocess.run([DMPL, command, "--help"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: dmpl " + command)


def test_the_first_policy_chats_as_shown_and_ends(tmp_path: Path) -> None:
    document = json.loads(_block("## A first policy", "json"))
    shown = _block("Save it as `greeter.json`", "").splitlines()
    inputs = [line.removeprefix("you> ") for line in shown if line.startswith("you> ")]
    expected = [line for line in shown if not line.startswith("you> ")]
    path = tmp_path / "greeter.json"
    path.write_text(json.dumps(document), encoding="utf-8")
    done = subprocess.run([DMPL, "chat", str(path)], input="\n".join(inputs) + "\n",
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    said = [line for line in done.stdout.splitlines() if line and not line.startswith("Chatting")]
    assert said == expected
    assert expected[-1].strip() == '(the conversation ended with "ready")'
