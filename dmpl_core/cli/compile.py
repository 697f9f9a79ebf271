"""``dmpl compile FILE.dmpl|FILE.dms [-o FILE.json]``: appendix A text or a DMS script (the W3C
Dialogue Manager Script; its ``run``/``use`` components are read from ``NAME.dms`` beside it) to a
policy document.

``--to-text`` goes the other way: a JSON document written back as text syntax; ``--to-dms``
writes it back as DMS.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dmpl_core.cli._load import report
from dmpl_core.dms import DoesNotFit, compile_dms_file, format_dms
from dmpl_core.errors import DmplError, TextSyntaxError
from dmpl_core.textsyntax import compile_text, format_document


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``compile`` subcommand."""
    p = subparsers.add_parser("compile", help="compile a .dmpl or .dms file to a JSON document",
                              description=__doc__)
    p.add_argument("file", help="the .dmpl or .dms file (a .json document with --to-text or "
                   "--to-dms)")
    p.add_argument("-o", "--output", help="where to write the result (default: stdout)")
    p.add_argument("--to-text", action="store_true",
                   help="write a JSON policy document back as text syntax")
    p.add_argument("--to-dms", action="store_true",
                   help="write a JSON policy document back as DMS")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compile (or format) one file; errors go to stderr as FILE:LINE:COL: message."""
    path = Path(args.file)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        print(f"{path}: cannot read: {exc}", file=sys.stderr)
        return 1
    try:
        if args.to_text or args.to_dms:
            out = _format(text, str(path), format_dms if args.to_dms else format_document)
        elif path.suffix == ".dms":
            out = json.dumps(compile_dms_file(path), indent=2, ensure_ascii=False) + "\n"
        else:
            out = _compile(text, str(path))
    except DoesNotFit as exc:
        print(f"{path}#{exc.pointer}: this document does not fit DMS: {exc.reason}",
              file=sys.stderr)
        return 1
    except DmplError as exc:
        return report(exc, str(path), sys.stderr)
    if args.output:
        try:
            Path(args.output).write_text(out, encoding="utf-8")
        except OSError as exc:
            print(f"{args.output}: cannot write: {exc}", file=sys.stderr)
            return 1
        # Like `dmpl synth`: say what was written, on stderr (stdout stays the output's).
        if args.to_text or args.to_dms:
            what = f"{out.count(chr(10))} lines of {'DMS' if args.to_dms else 'text syntax'}"
        else:
            what = _summary(out)
        print(f"wrote {args.output}: {what} from {path}", file=sys.stderr)
    else:
        sys.stdout.write(out)
    return 0


def _compile(text: str, source: str) -> str:
    doc = compile_text(text, source)
    return json.dumps(doc, indent=2, ensure_ascii=False) + "\n"


def _summary(out: str) -> str:
    doc = json.loads(out)
    name = doc.get("name")
    parts = [f"policy {name!r}" if isinstance(name, str) else "a policy document"]
    for key, what in (("fluents", "fluent"), ("intents", "intent"), ("utility", "utility rule")):
        n = len(doc.get(key) or ())
        if n:
            parts.append(f"{n} {what}{'s' if n != 1 else ''}")
    return ", ".join(parts)


def _format(text: str, source: str, formatter: Callable[[Any], str]) -> str:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise TextSyntaxError(f"not JSON: {exc.msg}", exc.lineno, exc.colno, "", source) from None
    return formatter(doc)
