"""Where a learned policy's errors after a user turn are, against what the test transcripts
themselves agree on.

    python bench/error_kinds.py STAR_DIR [--seed 0]

For each task (``STAR_DIR/<task>/{train,test}``) the policy is learned from the training
transcripts and replayed, teacher forced, on the test ones. The scored turns right after a
user turn of three kinds (told apart by a regular expression on the user's text, so English
only) are counted: a closing before the bot has asked ``anything_else``, a closing after it,
and a bare greeting opening the conversation; and the turns right after a backend event. For
each kind it prints the policy's accuracy and the *test majority*: what always answering with
the test transcripts' most common act there would score, task by task (after an event, for
each act before the event and event), the ceiling of any reading of those turns.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dmpl_core import load_program  # noqa: E402  (bench/ is the script's folder)
from dmpl_core.synthesis import (  # noqa: E402
    PolicyReplayer,
    Transcript,
    evaluate,
    load_transcripts,
    synthesize,
)

CLOSING = re.compile(r"\b(bye|goodbye|thanks?|thank you|that'?s all|that is all|that's it|"
                     r"nothing else|no more)\b")
BARE_GREETING = re.compile(r"^\W*(hi|hello|hey|good (morning|afternoon|evening)|greetings)"
                           r"( there)?\W*$")
ASK_MORE = "anything_else"
KINDS = ("closing, anything_else not yet asked", "closing, anything_else already asked",
         "bare greeting opening the conversation", "after a backend event")


def kind_of(t: Transcript, i: int, asked: bool) -> tuple[str, str] | None:
    """The kind of the scored turn ``i`` and the context its test majority is taken in
    (``None``: not after a user turn of a counted kind, nor after an event)."""
    prev = t.turns[i - 1] if i > 0 else None
    if prev is None:
        return None
    if prev.speaker == "event":
        before = next((x.intent for x in reversed(t.turns[:i - 1]) if x.speaker == "system"), "")
        return KINDS[3], f"{before} {prev.intent}"
    if prev.speaker != "user":
        return None
    text = (prev.text or "").lower().strip()
    if i <= 3 and BARE_GREETING.search(text):
        return KINDS[2], ""
    if CLOSING.search(text):
        return (KINDS[1] if asked else KINDS[0]), ""
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("star", type=Path)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    totals: dict[str, list[int]] = defaultdict(lambda: [0, 0, 0])  # turns, ours, majority
    scored = errors = 0
    for task in sorted(p.name for p in a.star.iterdir() if (p / "train").is_dir()):
        train = load_transcripts([a.star / task / "train"])
        test = load_transcripts([a.star / task / "test"])
        doc = synthesize(train, seed=a.seed).document
        report = evaluate(PolicyReplayer(load_program(doc)), test)
        by_id = {t.id: t for t in test}
        acts: dict[tuple[str, str], Counter[str]] = defaultdict(Counter)
        ours: Counter[str] = Counter()
        for entry in report["transcripts"]:
            t = by_id[entry["id"]]
            asked_by = [ASK_MORE in {x.intent for x in t.turns[:i] if x.speaker == "system"}
                        for i in range(len(t.turns))]
            for p in entry["teacher_forced"]:
                i, right = p["index"], p["predicted"] == p["actual"]
                scored += 1
                errors += not right
                found = kind_of(t, i, asked_by[i])
                if found is not None:
                    acts[found][p["actual"]] += 1
                    ours[found[0]] += right
        per_kind: dict[str, list[int]] = defaultdict(lambda: [0, 0])  # turns, majority
        for (k, _), seen in acts.items():
            per_kind[k][0] += sum(seen.values())
            per_kind[k][1] += seen.most_common(1)[0][1]
        for k, (n, top) in per_kind.items():
            row = totals[k]
            row[0], row[1], row[2] = row[0] + n, row[1] + ours[k], row[2] + top
            print(f"{task:16s} {k:40s} {n:4d} turns  ours {ours[k]:4d}  test majority {top:4d}",
                  flush=True)
    print(f"\n{scored} scored turns, {errors} errors")
    print(f"{'kind':40s} {'turns':>6s} {'ours':>6s} {'test majority':>14s}")
    for k in KINDS:
        n, o, top = totals[k]
        if n:
            print(f"{k:40s} {n:6d} {o / n:6.3f} {top / n:14.3f}")


if __name__ == "__main__":
    main()
