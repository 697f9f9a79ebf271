"""``dmpl serve``: run the service (registered through the ``dmpl.commands`` entry point)."""

from __future__ import annotations

import argparse
import gc
import json
import sys
from importlib import resources
from pathlib import Path
from typing import Any

from server.settings import Settings


def bundled_examples() -> list[str]:
    """The example policies shipped with dmpl_core (``dmpl_core/examples``), one file each:
    where an example comes as JSON and as ``.dmpl`` text (gcd, lcm, cake_vendor), the JSON
    document, which carries its readable name and description (the text is the same idea in
    appendix A form, for ``dmpl chat`` and ``dmpl compile``)."""
    try:
        folder = resources.files("dmpl_core") / "examples"
    except ModuleNotFoundError:
        return []
    if not folder.is_dir():
        return []
    chosen: dict[str, str] = {}
    for p in sorted(folder.iterdir(), key=lambda p: p.name):
        stem, _, suffix = p.name.rpartition(".")
        if suffix == "json" or (suffix == "dmpl" and stem not in chosen):
            chosen[stem] = str(p)
    return sorted(chosen.values())


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    p.add_argument("--db", metavar="URL", help="database URL (default: DATABASE_URL or a "
                   "SQLite file dmpl-studio.db in the current folder)")
    p.add_argument("--load", metavar="FILE", nargs="+", default=[],
                   help="policy files to create or update on start")
    p.add_argument("--examples", action="store_true", help="load the bundled example policies")
    p.add_argument("--log-level", default="info", choices=["debug", "info", "warning", "error"])
    p.add_argument("--access-log", action="store_true",
                   help="log every request (off by default: a line per chat message costs "
                   "about 5%% of a turn's server time)")


def settings_from(args: argparse.Namespace) -> Settings:
    overrides: dict[str, Any] = {}
    if args.db:
        overrides["database_url"] = args.db
    files = list(args.load) + (bundled_examples() if args.examples else [])
    if files:
        overrides["load"] = files
    return Settings(**overrides)


def run(args: argparse.Namespace) -> int:
    # What is imported and built before the first request lives as long as the process:
    # the collector's passes over it (three full ones, about 0.2 s of a 1.3 s start,
    # measured) find nothing. It is off until the app has started (``server._gc.settle``).
    gc.disable()
    import uvicorn

    from server._loader import LoadError
    from server.app import create_app
    from server.headers import uvicorn_options

    for f in args.load:
        if not Path(f).is_file():
            print(f"dmpl serve: {f}: no such file", file=sys.stderr)
            return 2
    settings = settings_from(args)
    app = create_app(settings)
    where = f"http://{args.host}:{args.port}"
    print(f"dmpl serve: {where}/ (API docs at {where}/docs, health at {where}/healthz)",
          file=sys.stderr, flush=True)
    try:
        uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level,
                    access_log=args.access_log or settings.access_log,
                    **uvicorn_options(settings))
    except LoadError as exc:
        print(f"dmpl serve: {exc}", file=sys.stderr)
        return 2
    return 0


def openapi_document() -> dict[str, Any]:
    """The service's OpenAPI document, as ``/openapi.json`` serves it (no database touched)."""
    from server.app import create_app

    document: dict[str, Any] = create_app(Settings(database_url="sqlite://",
                                                   api_token="-")).openapi()
    return document


def openapi_text() -> str:
    """The document as ``dmpl openapi`` writes it: indented, one trailing newline, stable
    (what web/src/api/openapi.json holds and the studio's types are generated from)."""
    return json.dumps(openapi_document(), indent=2, ensure_ascii=False) + "\n"


def write_openapi(args: argparse.Namespace) -> int:
    text = openapi_text()
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        Path(args.output).write_text(text, encoding="utf-8")
        print(f"dmpl openapi: wrote {args.output}", file=sys.stderr)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("serve", help="run the HTTP service (API, chat channel, studio)")
    add_arguments(p)
    p.set_defaults(func=run)
    o = subparsers.add_parser("openapi", help="write the service's OpenAPI document (JSON)")
    o.add_argument("--output", "-o", metavar="FILE", help="file to write (default: stdout)")
    o.set_defaults(func=write_openapi)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m server")
    sub = parser.add_subparsers(dest="command")
    register(sub)
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in ("serve", "openapi", "-h", "--help"):
        argv = ["serve", *argv]
    args = parser.parse_args(argv)
    code: int = args.func(args)
    return code
