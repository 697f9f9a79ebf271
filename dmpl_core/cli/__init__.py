"""The ``dmpl`` command. Subcommands are the public modules of this package (each with a
``register(subparsers)``), plus any registered by installed packages under the
``dmpl.commands`` entry-point group (the server adds ``serve`` that way, so that dmpl_core never
imports it)."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence
from importlib.metadata import entry_points

from dmpl_core.errors import DmplError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dmpl", description="Write, run and learn DMPL dialogue policies."
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            module = importlib.import_module(f"{__name__}.{info.name}")
            module.register(sub)
    for ep in sorted(entry_points(group="dmpl.commands"), key=lambda e: e.name):
        try:
            register = ep.load()
        except ImportError as e:  # installed without its dependencies (the library alone)
            _unavailable(sub, ep.name, e)
            continue
        register(sub)
    return parser


def _unavailable(sub: argparse._SubParsersAction, name: str, error: ImportError) -> None:
    """A command whose package cannot be imported: said when it is asked for, not on every
    other command."""
    why = f"dmpl: the '{name}' command is unavailable: {error}"
    p = sub.add_parser(name, help=f"(unavailable here: {error})", add_help=False)

    def run(_args: argparse.Namespace) -> int:
        print(why, file=sys.stderr)
        return 2

    p.set_defaults(func=run, takes_any=True)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra and not getattr(args, "takes_any", False):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        code = args.func(args)
    except DmplError as e:
        print(f"dmpl {args.command}: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
