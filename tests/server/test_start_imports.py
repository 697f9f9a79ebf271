"""The server starts with what a turn needs: the numeric stack is for synthesis and the
classifier, and is imported when one of them first runs (issue 11, ready on /healthz)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


CHECK = """
import sys
from server.app import create_app
print(sorted(m for m in ("numpy", "scipy", "sklearn") if m in sys.modules))
from server.bodies import BodyError, parse_json
try:
    parse_json(b"[" * 300 + b"]" * 300)
except BodyError as e:
    print("refused at", e.pos)
print("numpy" in sys.modules)
"""


def test_the_app_imports_no_numeric_library_until_one_is_needed() -> None:
    run = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True,
                         cwd=ROOT, check=True)
    # a body nested past the limit is still refused where it passes it, numpy finding where
    assert run.stdout.splitlines() == ["[]", "refused at 256", "True"]
