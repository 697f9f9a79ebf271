"""The wheel's build hook (hatch_build.py): when it rebuilds the studio, and what it says when
it cannot. The whole build is web/e2e/wheel.test.mjs."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _hook() -> ModuleType:
    spec = importlib.util.spec_from_file_location("hatch_build", ROOT / "hatch_build.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _web(tmp_path: Path) -> Path:
    web = tmp_path / "web"
    (web / "src").mkdir(parents=True)
    (web / "src" / "main.tsx").write_text("x")
    (web / "package.json").write_text("{}")
    return web


def _touch(path: Path, mtime: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("built")
    os.utime(path, (mtime, mtime))


def test_a_build_is_fresh_only_when_complete_and_newer_than_every_source(tmp_path: Path) -> None:
    hook = _hook()
    web = _web(tmp_path)
    source = (web / "src" / "main.tsx").stat().st_mtime
    assert not hook.is_fresh(web)
    _touch(web / "dist" / "index.html", source + 10)
    assert not hook.is_fresh(web), "no widget.js: incomplete"
    _touch(web / "dist" / "widget.js", source + 10)
    assert hook.is_fresh(web)
    os.utime(web / "package.json", (source + 20, source + 20))
    assert not hook.is_fresh(web), "a newer package.json"
    # An unpacked sdist: every file has the same time stamp.
    for p in [*web.rglob("*")]:
        if p.is_file():
            os.utime(p, (source, source))
    assert hook.is_fresh(web)


def test_without_npm_the_build_stops_saying_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                              ) -> None:
    hook = _hook()
    web = _web(tmp_path)
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    with pytest.raises(hook.StudioBuildError, match="npm is not installed"):
        hook.build_studio(web)
