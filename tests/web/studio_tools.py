"""Helpers for running the studio's own test suites (Vitest, Playwright flows) from pytest."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

WEB = Path(__file__).resolve().parents[2] / "web"
CHROMIUM_CANDIDATES = ("chromium", "chromium-browser")


class StudioToolMissing(RuntimeError):
    """A tool the studio's tests need is not installed; the message says which and how."""


def npm() -> str:
    found = shutil.which("npm")
    if found is None:
        raise StudioToolMissing("npm is not installed: the studio's tests need Node.js 20+ and npm")
    return found


def chromium() -> str:
    configured = os.environ.get("CHROMIUM_PATH")
    if configured:
        return configured
    for name in CHROMIUM_CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    raise StudioToolMissing(
        "Chromium is not installed: the studio's flow tests drive Debian's chromium "
        "(apt-get install chromium) or the browser named by CHROMIUM_PATH"
    )


def run(args: list[str], timeout: float, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """Run a command in web/ and capture its output."""
    return subprocess.run(
        args, cwd=WEB, env={**os.environ, **(env or {})}, capture_output=True, text=True,
        timeout=timeout, check=False,
    )


def ensure_installed() -> None:
    """Install the locked npm packages when node_modules is missing or older than the lock file."""
    modules = WEB / "node_modules" / ".package-lock.json"
    lock = WEB / "package-lock.json"
    if modules.exists() and modules.stat().st_mtime >= lock.stat().st_mtime:
        return
    done = run([npm(), "ci", "--no-audit", "--no-fund"], timeout=600)
    if done.returncode != 0:
        raise RuntimeError(f"npm ci failed in web/:\n{done.stdout}\n{done.stderr}")


def _newest_source() -> float:
    sources = [WEB / "index.html", WEB / "vite.config.ts", WEB / "vite.widget.config.ts",
               WEB / "package-lock.json"]
    sources += [p for p in (WEB / "src").rglob("*") if p.is_file()]
    return max(p.stat().st_mtime for p in sources)


def ensure_built() -> None:
    """Build web/dist when it is missing or older than any source file."""
    index = WEB / "dist" / "index.html"
    if index.exists() and index.stat().st_mtime >= _newest_source():
        return
    done = run([npm(), "run", "build"], timeout=600)
    if done.returncode != 0:
        raise RuntimeError(f"the studio does not build:\n{done.stdout}\n{done.stderr}")
