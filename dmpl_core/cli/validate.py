"""``dmpl validate FILE``: errors and warnings with their JSON Pointers; exit 1 on errors."""

from __future__ import annotations

import argparse
import json

from dmpl_core.cli._load import read_document
from dmpl_core.errors import Issue, TextSyntaxError, ValidationError
from dmpl_core.validation import validate


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("validate", help="check a policy (JSON, .dmpl or .dms) for errors and warnings")
    p.add_argument("file", metavar="FILE")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=run)


def _line(kind: str, issue: Issue) -> str:
    text = f"{kind} {issue.pointer or '/'}: {issue.message}"
    if issue.suggestion:
        text += f" (suggestion: {issue.suggestion})"
    return text


def run(args: argparse.Namespace) -> int:
    try:
        doc = read_document(args.file)
    except ValidationError as e:
        errors, warnings = e.issues, []
    except TextSyntaxError as e:
        print(f"{e.source or args.file}:{e.line}:{e.column}: {e.message}")
        return 1
    else:
        report = validate(doc)
        errors, warnings = report.errors, report.warnings
    if args.json:
        print(json.dumps({"valid": not errors, "errors": [i.to_json() for i in errors],
                          "warnings": [i.to_json() for i in warnings]}, indent=2))
    else:
        for issue in errors:
            print(_line("error", issue))
        for issue in warnings:
            print(_line("warning", issue))
        print(f"{args.file}: {len(errors)} error(s), {len(warnings)} warning(s)")
    return 1 if errors else 0
