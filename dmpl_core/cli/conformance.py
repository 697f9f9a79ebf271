"""``dmpl conformance CASE.json…``: one PASS/FAIL line per case; exit 0 only if all pass."""

from __future__ import annotations

import argparse
import json

from dmpl_core.conformance import run_file


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("conformance", help="run conformance cases against this interpreter")
    p.add_argument("cases", nargs="+", metavar="CASE.json")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    results = [r for path in args.cases for r in run_file(path)]
    if args.json:
        print(json.dumps([r.to_json() for r in results], indent=2, ensure_ascii=False))
    else:
        for r in results:
            print(f"{'PASS' if r.passed else 'FAIL'} {r.name}  ({r.source})")
            for f in r.failures:
                print("    " + f.replace("\n", "\n    "))
        passed = sum(r.passed for r in results)
        print(f"{passed} passed, {len(results) - passed} failed")
    return 0 if all(r.passed for r in results) else 1
