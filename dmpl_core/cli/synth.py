"""``dmpl synth PATH… -o POLICY.json [--seed N] [--report REPORT.json] [--base POLICY]
[--no-order-slots]``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from dmpl_core.cli._load import read_document, report
from dmpl_core.errors import DmplError, TranscriptError, ValidationError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("synth", help="learn a policy from transcripts (Plan-MCMC)")
    p.add_argument("paths", nargs="+", metavar="PATH", help="transcript files or folders")
    p.add_argument("-o", "--output", required=True, metavar="POLICY.json")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--report", metavar="REPORT.json", help="write the search report here")
    p.add_argument("--iterations", type=int, default=None, help="iterations per chain")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--base", metavar="POLICY", help="start from this policy (JSON or .dmpl) "
                   "and keep its statements whose note starts with [locked]")
    p.add_argument("--order-slots", action=argparse.BooleanOptionalAction, default=True,
                   help="learn action labels built from what the user named "
                   "(statement.cake.ready.vanilla.layer) as templates the policy fills "
                   "(default); --no-order-slots learns every label whole")
    p.set_defaults(func=run)


class _Bar:
    """The progress bar on stderr; ``synthesize`` tells it the total (``on_plan``)."""

    def __init__(self) -> None:
        self.total = 1

    def plan(self, total: int) -> None:
        self.total = max(1, total)

    def show(self, it: int, cost: float, rate: float) -> None:
        width = 30
        done = int(width * min(it, self.total) / self.total)
        sys.stderr.write(f"\r[{'#' * done}{'.' * (width - done)}] {it}/{self.total} "
                         f"best cost {cost:.2f} acceptance {rate:.0%}")
        sys.stderr.flush()


def _problems(exc: TranscriptError) -> int:
    for p in exc.problems:
        print(f"error: {p.location()}: {p.reason}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    from dmpl_core.synthesis import Options, TranscriptFiles, synthesize

    try:
        # read as a stream, a file at a time, once per pass of the synthesis
        transcripts = TranscriptFiles(args.paths)
    except TranscriptError as exc:
        return _problems(exc)
    base = None
    if args.base:
        try:
            base = read_document(args.base)
        except DmplError as exc:
            report(exc, args.base, sys.stderr)
            return 2
    try:
        bar = None if args.quiet else _Bar()
        result = synthesize(transcripts, seed=args.seed, options=Options(iterations=args.iterations),
                            progress=bar.show if bar else None, on_plan=bar.plan if bar else None,
                            base=base, order_slots=args.order_slots)
    except ValidationError as exc:
        report(exc, args.base, sys.stderr)
        return 2
    except TranscriptError as exc:
        if bar is not None:
            sys.stderr.write("\n")
        return _problems(exc)
    except DmplError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if bar is not None:
        sys.stderr.write("\n")
    for w in result.warnings:
        print(f"warning: {w}", file=sys.stderr)
    Path(args.output).write_text(json.dumps(result.document, indent=1, ensure_ascii=False) + "\n",
                                 encoding="utf-8")
    if args.report:
        Path(args.report).write_text(json.dumps(result.report, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.output}: {result.report['rules']} rules from {result.report['transcripts']} "
          f"transcripts in {result.report['seconds']:.2f}s", file=sys.stderr)
    return 0
