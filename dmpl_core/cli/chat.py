"""``dmpl chat FILE``: talk to a policy in the terminal (``/vars``, ``/trace``, ``/quit``)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, TextIO

from dmpl_core.cli._load import read_document, report
from dmpl_core.errors import DmplError
from dmpl_core.limits import Limits
from dmpl_core.program import Program, load_program
from dmpl_core.session import Session, Turn

HELP = """Type to talk. Commands:
  /vars             the policy's variables now
  /trace            why the bot did what it did in the last turn (plans, warnings)
  /intent NAME      send an intent instead of text
  /event NAME       what the backend reports (query_success): an intent without words
  /restart [SEED]   start over (optionally with another random seed)
  /help             this text
  /quit             leave"""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("chat", help="chat with a policy (JSON, .dmpl or .dms) in the terminal")
    p.add_argument("file", metavar="FILE")
    p.add_argument("--seed", type=int, default=0, help="random seed of the session (default 0)")
    p.set_defaults(func=run)


def render_act(payload: Any) -> str:
    """An act as a person reads it: the text of a string or of a ``{"text": …}`` payload."""
    if isinstance(payload, str):
        return payload
    if isinstance(payload, dict):
        text = payload.get("text") or payload.get("utterance")
        intent = payload.get("intent")
        if isinstance(text, str):
            return f"{text}  [{intent}]" if isinstance(intent, str) else text
        if isinstance(intent, str):
            return f"[{intent}]"
    return json.dumps(payload, ensure_ascii=False)


def show_turn(turn: Turn, out: TextIO) -> None:
    for e in turn.events:
        kind = e["type"]
        if kind == "act":
            print(f"bot> {render_act(e['payload'])}", file=out)
        elif kind == "error":
            print(f"  ! {e['code']} at {e['pointer'] or '/'}: {e['message']}", file=out)
        elif kind == "diagnostic":
            print(f"  ! {e['code']}: {e['message']}", file=out)
        elif kind == "end":
            print(f"  (the conversation ended with {json.dumps(e['result'], ensure_ascii=False)})", file=out)


def show_trace(turn: Turn | None, out: TextIO) -> None:
    if turn is None or not turn.trace:
        print("  (nothing to explain for the last turn)", file=out)
        return
    for t in turn.trace:
        if t["type"] == "nlu":
            print(f"  [understood] {_reading(t)}", file=out)
        elif t["type"] in ("plan", "replan"):
            print(f"  [{t['type']} at {t['pointer'] or '/'}] {t.get('reason', '')}", file=out)
        else:
            print(f"  [{t['type']}] {t.get('message', '')}", file=out)


def _reading(t: dict[str, Any]) -> str:
    """An NLU trace entry in words: 'size.large (83%); runner-up size.small (41%)'."""
    def pct(v: Any) -> str:
        return f"{round(float(v) * 100)}%"
    if t.get("intent") is not None:
        exact = "exact example" if float(t["confidence"]) >= 1.0 else (
            f"an example other intents share, {pct(t['confidence'])}")
        text = f"{t['intent']} ({exact if t.get('exact') else pct(t['confidence'])})"
    elif t.get("best") is not None:
        text = f"no intent (nearest {t['best']} at {pct(t['confidence'])}, below the threshold)"
    else:
        text = "no intent (the policy has no examples)"
    second = t.get("runner_up")
    return text + (f"; runner-up {second['intent']} ({pct(second['confidence'])})" if second else "")


def load(path: str) -> Program:
    return load_program(read_document(path))


def converse(program: Program, seed: int, inp: TextIO, out: TextIO, interactive: bool) -> int:
    name = program.document.get("name") or "this policy"
    print(f"Chatting with {name}. /help lists the commands.", file=out)
    session = Session(program, seed=seed, limits=Limits())
    first = session.start()
    show_turn(first, out)
    last: Turn | None = first
    while True:
        if interactive:
            out.write("you> ")
            out.flush()
        line = inp.readline()
        if not line:
            print(file=out)
            return 0
        line = line.strip()
        if not line:
            continue
        if line.startswith("/"):
            cmd, _, arg = line.partition(" ")
            if cmd == "/quit":
                return 0
            if cmd == "/help":
                print(HELP, file=out)
            elif cmd == "/vars":
                print(json.dumps(session.variables, indent=2, ensure_ascii=False), file=out)
            elif cmd == "/trace":
                show_trace(last, out)
            elif cmd == "/restart":
                seed = int(arg) if arg.strip().lstrip("-").isdigit() else seed
                session = Session(program, seed=seed, limits=Limits())
                first = session.start()
                show_turn(first, out)
                last = first
            elif cmd in ("/intent", "/event") and arg.strip():
                last = _send(session, out, None, arg.strip())
            else:
                print(f"  unknown command {cmd}; /help lists them", file=out)
            continue
        last = _send(session, out, line, None)


def _send(session: Session, out: TextIO, text: str | None, intent: str | None) -> Turn | None:
    try:
        turn = session.input(text=text, intent=intent)
    except DmplError as e:
        print(f"  ! {e} — /restart to start over", file=out)
        return None
    show_turn(turn, out)
    return turn


def run(args: argparse.Namespace) -> int:
    try:
        program = load(args.file)
    except DmplError as e:
        return report(e, args.file, sys.stderr)
    return converse(program, args.seed, sys.stdin, sys.stdout, sys.stdin.isatty())
