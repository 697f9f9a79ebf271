"""``dmpl simulate POLICY --conversations N -o DIR [--seed S] [--jsonl]``: simulated users
talking to a policy, written as transcripts (a realistic load for tests and synthesis)."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from dmpl_core.cli._load import read_document, report
from dmpl_core.errors import DmplError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("simulate", help="simulated users talking to a policy, "
                              "written as transcripts")
    p.add_argument("policy", metavar="POLICY", help="a policy file (JSON or .dmpl) or a bundled "
                   "example's name")
    p.add_argument("-n", "--conversations", type=int, required=True, metavar="N")
    p.add_argument("-o", "--output", required=True, metavar="DIR")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--skip", type=float, default=0.15,
                   help="chance a user turn skips what was asked (default 0.15)")
    p.add_argument("--change", type=float, default=0.1,
                   help="chance a user turn changes an earlier answer (default 0.1)")
    p.add_argument("--patience", type=int, default=3,
                   help="the user hangs up once the policy has said the same act this many "
                   "times in a row (default 3; 0: never)")
    p.add_argument("--labelled", action="store_true",
                   help="keep the intent on user turns (a real log has only the words)")
    p.add_argument("--jsonl", action="store_true",
                   help="one JSON Lines file DIR/simulated.jsonl instead of a file each")
    p.add_argument("--quiet", action="store_true", help="no progress count")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dmpl_core import load_program
    from dmpl_core.synthesis.simulate import Noise, simulate

    if args.conversations < 1:
        print("error: --conversations must be at least 1", file=sys.stderr)
        return 2
    for name in ("skip", "change"):
        if not 0.0 <= getattr(args, name) <= 1.0:
            print(f"error: --{name} must be from 0 to 1", file=sys.stderr)
            return 2
    if args.patience < 0:
        print("error: --patience must be 0 or more", file=sys.stderr)
        return 2
    try:
        program = load_program(read_document(args.policy))
    except DmplError as exc:
        report(exc, args.policy, sys.stderr)
        return 2
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    noise = Noise(skip=args.skip, change=args.change, labelled=args.labelled,
                  patience=args.patience)
    with contextlib.ExitStack() as stack:
        stream = (stack.enter_context(open(out / "simulated.jsonl", "w", encoding="utf-8"))
                  if args.jsonl else None)
        for k, t in enumerate(simulate(program, args.conversations, args.seed, noise), 1):
            line = json.dumps(t.to_json(), ensure_ascii=False)
            if stream is not None:
                stream.write(line + "\n")
            else:
                (out / f"{t.id}.json").write_text(line + "\n", encoding="utf-8")
            if not args.quiet and (k % 50 == 0 or k == args.conversations):
                sys.stderr.write(f"\r{k}/{args.conversations} conversations")
                sys.stderr.flush()
    if not args.quiet:
        sys.stderr.write("\n")
    print(f"wrote {args.conversations} transcripts to {out}", file=sys.stderr)
    return 0
