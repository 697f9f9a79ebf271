"""Build hook: the wheel carries the migrations and the built studio (the sdist, the latter).

The repository keeps the schema's history at the top level (``migrations/``); the wheel
ships it as ``server/migrations``, where ``server/db/migrate.py`` looks first.

``web/dist`` is rebuilt with npm when it is missing or older than any of the studio's
sources, then the wheel takes it in as ``server/studio`` (where ``dmpl serve`` looks first)
and the sdist keeps it beside the sources, so that installing from the sdist needs no
Node.js. An editable install (``pip install -e .``) builds nothing: a checkout serves
``web/dist`` directly.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

# What the studio's build reads; web/dist is stale when any of them is newer.
_SOURCES = ("index.html", "package.json", "package-lock.json", "tsconfig.json",
            "vite.config.ts", "vite.widget.config.ts")
# What a complete build holds: the studio and the embeddable chat widget.
_OUTPUTS = ("index.html", "widget.js")


class StudioBuildError(RuntimeError):
    """The studio could not be built; the message says why and what to do."""


def _newest_source(web: Path) -> float:
    files = [web / name for name in _SOURCES if (web / name).is_file()]
    files += [p for p in (web / "src").rglob("*") if p.is_file()]
    return max(p.stat().st_mtime for p in files)


def is_fresh(web: Path) -> bool:
    """Whether ``web/dist`` holds a complete build at least as new as every source."""
    outputs = [web / "dist" / name for name in _OUTPUTS]
    if not all(p.is_file() for p in outputs):
        return False
    # ">=": an unpacked sdist gives every file the same time stamp.
    return min(p.stat().st_mtime for p in outputs) >= _newest_source(web)


def build_studio(web: Path) -> None:
    """``npm ci`` (when node_modules is missing) and ``npm run build`` in ``web``."""
    npm = shutil.which("npm")
    if npm is None:
        raise StudioBuildError(
            "building dmpl-studio needs the studio built, and npm is not installed: install "
            "Node.js 20+ with npm, or run `npm ci && npm run build` in web/ on a machine that has "
            "it (a fresh web/dist is used as it is)")
    if not (web / "src").is_dir():
        raise StudioBuildError(f"{web / 'src'}: the studio's sources are missing")
    steps = [[npm, "run", "build"]]
    if not (web / "node_modules").is_dir():
        steps.insert(0, [npm, "ci", "--no-audit", "--no-fund", "--loglevel=error"])
    for step in steps:
        done = subprocess.run(step, cwd=web, check=False, env=os.environ.copy())
        if done.returncode != 0:
            raise StudioBuildError(f"`{' '.join(step[1:])}` failed in {web} "
                                   f"(exit {done.returncode}; its output is above)")


class StudioBuildHook(BuildHookInterface):  # type: ignore[misc]
    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict[str, Any]) -> None:
        if self.target_name == "wheel" and version == "editable":
            return
        web = Path(self.root) / "web"
        if not is_fresh(web):
            self.app.display_info("building the studio (web/) with npm")
            build_studio(web)
        if self.target_name == "wheel":
            build_data["force_include"][str(Path(self.root) / "migrations")] = "server/migrations"
            build_data["force_include"][str(web / "dist")] = "server/studio"
