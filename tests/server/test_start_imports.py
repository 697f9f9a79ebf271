"""The server starts with what a turn needs: the numeric stack is for synthesis and the
classifier, imported when one of them first runs or by the classifier's warm-up once the
service answers (issue 11, ready on /healthz)."""

from __future__ import annotations

import asyncio
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from conftest import Running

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


@pytest.mark.anyio
async def test_the_service_answers_before_the_classifiers_warm_up_is_done(
        running: Running, monkeypatch: pytest.MonkeyPatch) -> None:
    """Warming the classifier (numpy's import) is a fifth of a start: it runs once the
    service is up, not before it answers."""
    began, release, done = threading.Event(), threading.Event(), threading.Event()

    def slow_warm_up() -> None:
        began.set()
        release.wait(5)
        done.set()

    monkeypatch.setattr("server.app._warm_nlu", slow_warm_up)
    monkeypatch.setattr("server.app.WARM_UP_AFTER_S", 0.0)
    async with running() as (_app, client):
        assert (await client.get("/healthz")).status_code == 200
        assert not done.is_set()
        assert await asyncio.to_thread(began.wait, 5)  # ... and it does run
        release.set()
        assert await asyncio.to_thread(done.wait, 5)
