"""Synthesis benchmark: per task, both metrics for the synthesized policy (run by the
interpreter) and the 4-gram baseline, synthesis wall time and peak memory; then the
time for 5..100 transcripts and the fitted growth exponent.

    python bench/synthesis.py CAKE_DIR STAR_DIR [--quick] [--seeds K]

It first prints the readability figures (``bench/readability.py``): rules, statements per
rule and the largest rule of the learned weather and cake-vendor policies, beside the
hand-written cake vendor.

Then the leave-one-task-out summary on the STAR folders (``loto``): for each task, the
setting of ``LOTO_GRID`` (the gain a user label needs to be read before the history) with the
best mean accuracy on the *other* tasks, and that choice's score on the held-out task: what a
setting chosen without the task would score on it (seed 0, the executor of ``_model.py``,
which predicts exactly what the interpreter does). ``--skip-loto`` skips it. ``--loto
embedding`` chooses among ``EMBEDDING_GRID`` instead (the sentence-embedding reader's
weight, fixed or chosen per document; needs the ``embeddings`` extra); ``--loto sure`` among
``SURE_GRID`` (the confidence at which a reading of a pseudo-intent is trusted before the
history, ``synthesize(nlu_sure=…)``).

``--sure C`` (or ``none``) runs every synthesis of the table trusting readings from that
confidence (default: ``synthesize``'s). ``--embedding W[,W…]`` runs every synthesis of the table with that reader weight (a list:
chosen per document, leave one out, with the threshold; docs/synthesis.md).

After the cake-vendor row come two rows on ``bench/data/cake-more`` (``--more DIR``): ten
further conversations of the same store, other orders, written for this benchmark and
never used to choose a setting, scored after training on cake-vendor train, then on train
and test.

``--cake-loo`` instead leaves one cake-vendor conversation out at a time (train and test
together, and with ``--more DIR`` those too), listing every miss with the turns before it
(docs/synthesis.md, "Cake vendor, one conversation out"); with ``--slots``, on labels whose
order slots are templated (the upper bound of order slots); ``--no-order-slots`` learns
every label whole.

Teacher forcing is the exact parser of docs/synthesis.md. ``--seeds K`` (default 3) makes
every figure of ours the mean over seeds 0..K-1, and the star-dev mean line the headline:
the search is seeded, and a single seed can be a lucky draw.
"""

from __future__ import annotations

import argparse
import math
import time
import tracemalloc
from dataclasses import replace
from pathlib import Path
from typing import Any

import readability  # (bench/ is the script's folder)

from dmpl_core import load_program
from dmpl_core.synthesis import (
    ModelReplayer,
    NGramModel,
    NGramReplayer,
    Options,
    PolicyReplayer,
    Transcript,
    evaluate,
    load_transcripts,
    synthesize,
)
from dmpl_core.synthesis.synthesize import SURE_CONFIDENCE

EMBEDDING: Any = 0.0  # ``--embedding``: what every synthesis of the table reads with
SURE: Any = SURE_CONFIDENCE  # ``--sure``: the confidence every synthesis of the table trusts


def _timed(train: list[Transcript]) -> tuple[dict[str, Any], float, float]:
    """Wall time of an untraced run; peak Python heap from a second, traced run
    (tracing slows Python down several times, so it must not be timed)."""
    t0 = time.perf_counter()
    doc = synthesize(train, seed=0, nlu_embedding=EMBEDDING, nlu_sure=SURE).document
    seconds = time.perf_counter() - t0
    tracemalloc.start()
    synthesize(train, seed=0, options=Options(iterations=50, chains=1), nlu_embedding=EMBEDDING,
               nlu_sure=SURE)
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return doc, seconds, peak


def _over_seeds(train: list[Transcript], test: list[Transcript], k: int) -> tuple[float, float]:
    accs, alns = [], []
    for seed in range(k):
        doc = synthesize(train, seed=seed, nlu_embedding=EMBEDDING, nlu_sure=SURE).document
        s = evaluate(PolicyReplayer(load_program(doc)), test)["summary"]
        accs.append(s["accuracy"])
        alns.append(s["alignment"])
    return sum(accs) / k, sum(alns) / k


def task(name: str, train: list[Transcript], test: list[Transcript], seeds: int = 3
         ) -> tuple[float, ...]:
    """Print and return (ours acc, ours aln, 4-gram acc, 4-gram aln); ours over ``seeds``."""
    _, seconds, peak = _timed(train)
    acc, aln = _over_seeds(train, test, seeds)
    base = evaluate(NGramReplayer(NGramModel(train)), test)["summary"]
    print(f"{name:16s} ours acc {acc:.3f} aln {aln:+.3f} | "
          f"4-gram acc {base['accuracy']:.3f} aln {base['alignment']:+.3f} | "
          f"{seconds:5.2f}s {peak:6.1f} MiB  (n={len(train)}, test {len(test)})", flush=True)
    return acc, aln, base["accuracy"], base["alignment"]


LOTO_GRID: tuple[Any, ...] = (None, 0, 1, 2)
"""``synthesize(said_gain=…)`` settings the leave-one-task-out summary chooses among."""

EMBEDDING_GRID: tuple[Any, ...] = (0.0, 0.5, 0.75, 1.0, (0.0, 0.75))
"""``synthesize(nlu_embedding=…)`` settings ``--loto embedding`` chooses among (a pair:
chosen per document, leave one out)."""


SURE_GRID: tuple[Any, ...] = (None, 0.5, 0.6, 0.7, 0.8)
"""``synthesize(nlu_sure=…)`` settings ``--loto sure`` chooses among (None: never trusted)."""

KNOBS = {"said_gain": ("said_gain", LOTO_GRID), "embedding": ("nlu_embedding", EMBEDDING_GRID),
         "sure": ("nlu_sure", SURE_GRID)}


def loto(star: Path, knob: str = "sure") -> tuple[float, float]:
    """Print and return the leave-one-task-out (accuracy, alignment) over the STAR tasks; the
    other settings are ``synthesize``'s defaults."""
    arg, grid = KNOBS[knob]
    scores: dict[str, dict[Any, tuple[float, float]]] = {}
    for d in sorted(p for p in star.iterdir() if p.is_dir()):
        train, test = load_transcripts([d / "train"]), load_transcripts([d / "test"])
        for setting in grid:
            s = synthesize(train, seed=0, **{arg: setting})
            nlu = load_program(s.document).classifier
            got = evaluate(ModelReplayer(s.graph, s.rules, nlu=nlu), test)["summary"]
            scores.setdefault(d.name, {})[setting] = (got["accuracy"], got["alignment"])
    held: list[tuple[float, float]] = []
    for name, row in scores.items():
        others = [o for o in scores if o != name]

        def elsewhere(setting: Any, others: list[str] = others) -> float:
            return sum(scores[o][setting][0] for o in others) / len(others)

        best = max(grid, key=lambda g: (round(elsewhere(g), 9), -grid.index(g)))
        held.append(row[best])
        per = " ".join(f"{g}:{row[g][0]:.3f}" for g in grid)
        print(f"loto {name:16s} chosen {knob}={best} -> acc {row[best][0]:.3f} "
              f"aln {row[best][1]:+.3f}   (per setting: {per})", flush=True)
    acc = sum(a for a, _ in held) / len(held)
    aln = sum(b for _, b in held) / len(held)
    print(f"loto {'mean':16s} acc {acc:.3f} aln {aln:+.3f} (each task scored by the setting the "
          f"other tasks chose)")
    return acc, aln


MORE = Path(__file__).parent / "data" / "cake-more"  # ten further cake-vendor conversations


def slotted(t: Transcript) -> Transcript:
    """``t`` with each system-label token that the user's labels named earlier as a slot
    (``<>``): a user label's last token, or any token of a label of four or more; a system
    label equal to a user label is kept. Scoring on these labels is scoring act templates
    as if every slot were filled right (docs/synthesis.md, "Cake vendor, one conversation
    out")."""
    said: set[str] = set()
    users: set[str] = set()
    turns = []
    for turn in t.turns:
        label = turn.intent
        if turn.speaker == "user" and turn.labelled and label is not None:
            users.add(label)
            parts = label.split(".")
            said.update(parts[1:] if len(parts) >= 4 else parts[-1:])
        elif turn.speaker == "system" and turn.labelled and label and label not in users:
            head, *rest = label.split(".")
            turn = replace(turn, intent=".".join([head, *("<>" if p in said else p for p in rest)]))
        turns.append(turn)
    return replace(t, turns=tuple(turns))


def loo_conversations(cake: Path, slots: bool = False, order_slots: bool = True,
                      more: Path | None = None) -> tuple[float, float]:
    """Leave one cake-vendor conversation out, over train and test together: each is scored
    by the policy learned from the others (seed 0), beside the 4-gram trained on the same;
    every miss is printed with the three turns before it. Returns (ours, 4-gram) accuracy.
    ``slots``: on the ``slotted`` conversations; ``order_slots``: synthesis learns the
    composed labels as templates it fills (``synthesize(order_slots=...)``); ``more``: a
    folder of further conversations, left out in turn with the others."""
    every = load_transcripts([cake / "train", cake / "test", *([more] if more else [])])
    if slots:
        every = [slotted(t) for t in every]
    hits = {"ours": 0, "4-gram": 0}
    scored = 0
    for held in every:
        train = [t for t in every if t is not held]
        found = synthesize(train, seed=0, order_slots=order_slots)
        ours = evaluate(PolicyReplayer(load_program(found.document)), [held])
        base = evaluate(NGramReplayer(NGramModel(train)), [held])
        entry = ours["transcripts"][0]
        scored += len(entry["teacher_forced"])
        hits["ours"] += entry["correct"]
        hits["4-gram"] += base["transcripts"][0]["correct"]
        print(f"{held.id}: ours {entry['correct']} / {len(entry['teacher_forced'])}, "
              f"4-gram {base['transcripts'][0]['correct']}", flush=True)
        for p in entry["teacher_forced"]:
            if p["predicted"] != p["actual"]:
                before = [f"{t.speaker[0]}:{t.intent}" for t in held.turns[max(0, p["index"] - 3):p["index"]]]
                print(f"   turn {p['index']:2d}: said {p['actual']}, predicted {p['predicted']}, "
                      f"after {' '.join(before)}")
    print(f"leave one conversation out: ours acc {hits['ours'] / scored:.3f}, "
          f"4-gram {hits['4-gram'] / scored:.3f} ({scored} scored turns)")
    return hits["ours"] / scored, hits["4-gram"] / scored


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("cake", type=Path)
    ap.add_argument("star", type=Path)
    ap.add_argument("--quick", action="store_true", help="skip the scaling runs")
    ap.add_argument("--seeds", type=int, default=3, help="average ours over seeds 0..K-1")
    ap.add_argument("--skip-loto", action="store_true", help="skip the leave-one-task-out summary")
    ap.add_argument("--loto", choices=tuple(KNOBS), default="sure",
                    help="the setting the leave-one-task-out summary chooses")
    ap.add_argument("--embedding", default="0",
                    help="the sentence-embedding reader's weight (a comma list: chosen per document)")
    ap.add_argument("--sure", default=str(SURE_CONFIDENCE),
                    help="the confidence from which readings are trusted ('none': never)")
    ap.add_argument("--cake-loo", action="store_true",
                    help="only leave one cake-vendor conversation out, listing the misses")
    ap.add_argument("--slots", action="store_true",
                    help="with --cake-loo: on labels whose order slots are templated")
    ap.add_argument("--order-slots", action=argparse.BooleanOptionalAction, default=True,
                    help="with --cake-loo: synthesis learns composed labels as templates")
    ap.add_argument("--more", type=Path, default=None,
                    help="with --cake-loo: further cake-vendor conversations to leave out too "
                    "(bench/data/cake-more); without --cake-loo: scored after training on "
                    "cake-vendor train, and on train and test")
    args = ap.parse_args()
    if args.cake_loo:
        loo_conversations(args.cake, args.slots, args.order_slots, args.more)
        return
    global EMBEDDING, SURE
    SURE = None if args.sure.lower() == "none" else float(args.sure)
    weights = [float(w) for w in args.embedding.split(",")]
    EMBEDDING = weights[0] if len(weights) == 1 else weights
    readability.report(args.cake, args.star)
    task("cake-vendor", load_transcripts([args.cake / "train"]), load_transcripts([args.cake / "test"]),
         args.seeds)
    # conversations no setting was chosen on: other orders, by the same store policy
    more = load_transcripts([args.more or MORE])
    task("cake, further", load_transcripts([args.cake / "train"]), more, args.seeds)
    task("cake 7, further", load_transcripts([args.cake / "train", args.cake / "test"]), more,
         args.seeds)
    rows, pool = [], []
    for d in sorted(p for p in args.star.iterdir() if p.is_dir()):
        test = load_transcripts([d / "test"])
        rows.append(task(d.name, load_transcripts([d / "train"]), test, args.seeds))
        pool.extend(test)
    mean = [sum(r[i] for r in rows) / len(rows) for i in range(4)]
    print(f"{'star-dev mean':16s} ours acc {mean[0]:.3f} aln {mean[1]:+.3f} | "
          f"4-gram acc {mean[2]:.3f} aln {mean[3]:+.3f}  (ours: mean over seeds 0..{args.seeds - 1})")
    if not args.skip_loto:
        loto(args.star, args.loto)
    if args.quick:
        return
    sizes, times = [], []
    for n in (5, 10, 20, 50, 100):
        _, seconds, peak = _timed(pool[:n])
        sizes.append(n)
        times.append(seconds)
        print(f"scaling n={n:3d}: {seconds:6.2f}s {peak:6.1f} MiB")
    xs, ys = [math.log(n) for n in sizes], [math.log(t) for t in times]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sum(
        (x - mx) ** 2 for x in xs)
    print(f"time grows like n^{slope:.2f}")


if __name__ == "__main__":
    main()
