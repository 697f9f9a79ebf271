"""``dmpl evaluate POLICY.json PATH… [--json] [--baseline ngram4 --train PATH…]``.

The policy may be a JSON document or the text syntax (``.dmpl``). Exit codes: 0, or 2 with
one ``where: why`` line per problem on stderr (bad policy, bad transcripts, bad flags).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from dmpl_core.errors import DmplError, TextSyntaxError, TranscriptError, ValidationError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("evaluate", help="score a policy against transcripts")
    p.add_argument("policy", metavar="POLICY.json", help="a policy document (.json or .dmpl)")
    p.add_argument("paths", nargs="+", metavar="PATH", help="transcript files or folders")
    p.add_argument("--json", action="store_true", help="print the full report as JSON")
    p.add_argument("--baseline", choices=["ngram4"], help="also score a built-in baseline")
    p.add_argument("--train", nargs="+", metavar="PATH", help="transcripts to train the baseline")
    p.add_argument("--seed", type=int, default=0, help="the sessions' seed (random choices)")
    p.set_defaults(func=run)


def _public(report: dict[str, Any]) -> dict[str, Any]:
    return {
        "transcripts": [{k: e[k] for k in ("id", "teacher_forced", "free_run")}
                        for e in report["transcripts"]],
        "summary": {k: report["summary"][k] for k in ("accuracy", "alignment", "n_scored")},
    }


def run(args: argparse.Namespace) -> int:
    from dmpl_core import load_program
    from dmpl_core.cli._load import read_document, report
    from dmpl_core.synthesis import NGramModel, NGramReplayer, PolicyReplayer, evaluate
    from dmpl_core.synthesis.transcripts import load_transcripts

    if args.baseline and not args.train:
        print("error: --baseline needs --train PATH…", file=sys.stderr)
        return 2
    if args.train and not args.baseline:
        print("error: --train is for a baseline: add --baseline ngram4", file=sys.stderr)
        return 2
    try:
        program = load_program(read_document(args.policy))
    except (ValidationError, TextSyntaxError) as exc:
        report(exc, args.policy, sys.stderr)
        return 2
    except DmplError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        test = load_transcripts(args.paths)
        out = _public(evaluate(PolicyReplayer(program, seed=args.seed), test))
        if args.baseline:
            base = NGramReplayer(NGramModel(load_transcripts(args.train)))
            out["baseline"] = {"name": args.baseline, **_public(evaluate(base, test))}
    except TranscriptError as exc:
        for p in exc.problems:
            print(f"error: {p.location()}: {p.reason}", file=sys.stderr)
        return 2
    except DmplError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(out, indent=1, ensure_ascii=False))
    else:
        s = out["summary"]
        print(f"accuracy {s['accuracy']:.3f}  alignment {s['alignment']:.3f}  scored {s['n_scored']}")
        if "baseline" in out:
            b = out["baseline"]["summary"]
            print(f"{args.baseline}: accuracy {b['accuracy']:.3f}  alignment {b['alignment']:.3f}")
    return 0
