"""Where the built studio is: the one inside the package, else a checkout's ``web/dist``."""

from __future__ import annotations

from pathlib import Path

_SERVER = Path(__file__).resolve().parent


def studio_dir(configured: str | None) -> Path | None:
    """The folder served at ``/``: ``DMPL_WEB_DIR`` when set (an override), else the studio
    the wheel ships as ``server/studio``, else ``web/dist`` of the checkout this server runs
    from (after ``npm run build``); ``None`` when there is none (the API runs alone)."""
    if configured:
        path = Path(configured)
        return path if path.is_dir() else None
    for candidate in (_SERVER / "studio", _SERVER.parent / "web" / "dist"):
        if (candidate / "index.html").is_file():
            return candidate
    return None
