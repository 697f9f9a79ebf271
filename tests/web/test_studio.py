"""The studio's Vitest units and Playwright flows, run as part of the project's one test command."""

from __future__ import annotations

import sys

import pytest
import studio_tools as _studio

WHEEL_FLOW = "wheel.test.mjs"


@pytest.fixture(scope="module")
def installed() -> None:
    try:
        _studio.npm()
    except _studio.StudioToolMissing as exc:
        pytest.fail(str(exc))
    _studio.ensure_installed()


def _report(name: str, done: object) -> str:
    out = getattr(done, "stdout", "")
    err = getattr(done, "stderr", "")
    return f"{name} failed (exit {getattr(done, 'returncode', '?')}):\n{out[-20000:]}\n{err[-5000:]}"


def test_vitest_units(installed: None) -> None:
    done = _studio.run([_studio.npm(), "exec", "--", "vitest", "run"], timeout=300)
    assert done.returncode == 0, _report("vitest", done)


def test_typescript_and_build(installed: None) -> None:
    _studio.ensure_built()
    done = _studio.run([_studio.npm(), "exec", "--", "tsc", "-b"], timeout=300)
    assert done.returncode == 0, _report("tsc", done)


def test_playwright_flows(installed: None) -> None:
    try:
        browser = _studio.chromium()
    except _studio.StudioToolMissing as exc:
        pytest.fail(str(exc))
    _studio.ensure_built()
    # Every flow but the installed wheel's, which has its own test below (it builds and installs).
    flows = sorted(str(p.relative_to(_studio.WEB)) for p in (_studio.WEB / "e2e").glob("*.test.mjs")
                   if p.name != WHEEL_FLOW)
    done = _studio.run(
        ["node", "--test", "--test-concurrency=1", *flows],
        timeout=600,
        env={"CHROMIUM_PATH": browser, "DMPL_PYTHON": sys.executable},
    )
    assert done.returncode == 0, _report("the Playwright flows", done)


def test_installed_wheel(installed: None) -> None:
    """The wheel built from this checkout, installed into a fresh environment, serves the
    studio (web/e2e/wheel.test.mjs)."""
    try:
        browser = _studio.chromium()
    except _studio.StudioToolMissing as exc:
        pytest.fail(str(exc))
    _studio.ensure_built()
    done = _studio.run(
        ["node", "--test", f"e2e/{WHEEL_FLOW}"],
        timeout=600,
        env={"CHROMIUM_PATH": browser, "DMPL_PYTHON": sys.executable},
    )
    assert done.returncode == 0, _report("the installed wheel's flow", done)
