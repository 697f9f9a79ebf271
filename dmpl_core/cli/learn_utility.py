"""`dmpl learn-utility`: learn utility rules from a document's preferences and trajectories.

Only the arguments are here: the learning (SciPy) took 0.8 s to import, which every other
``dmpl`` command, ``dmpl serve`` among them, paid at start (``_learn_utility`` has the rest).
"""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "learn-utility",
        help="learn utility rules from preferences (ranking pursuit, §6.4)",
        description="Learn {fluent, points} utility rules from DOC's preferences and/or "
        "trajectories (later situations preferred) and write DOC with them added to its utility.",
    )
    p.add_argument("doc", metavar="DOC", help="policy document (JSON)")
    p.add_argument("-o", "--output", metavar="DOC2", required=True, help="where to write DOC2")
    p.add_argument(
        "--trajectories",
        metavar="FILE",
        help="JSON list of trajectories, each a list of situations in time order",
    )
    p.add_argument(
        "--dense",
        action="store_true",
        help="every later situation over every earlier one (default: last over first)",
    )
    p.add_argument("--plot", metavar="PNG", help="write the violations curve (needs matplotlib)")
    p.add_argument("--report", metavar="FILE", help="write the learned utility report (JSON)")
    p.add_argument("--max-fluents", type=int, default=None, metavar="N")
    p.add_argument("--knots", type=int, default=6, metavar="K", help="knots per potential")
    p.add_argument("--smoothness", type=float, default=1.0, metavar="S")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--ignore-existing",
        action="store_true",
        help="learn as if DOC had no utility rules (by default the rules learned add to them)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dmpl_core.cli._learn_utility import run as learn

    return learn(args)
