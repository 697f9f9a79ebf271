"""Synthesis at the scale of a conversation log: wall time, peak memory, rules and held-out
quality for 100, 1 000 (and, with ``--big``, 10 000) simulated transcripts.

    python bench/synthesis_scale.py STAR_TASK_DIR [--sizes 100 1000] [--big] [--workdir DIR]

The users are ``dmpl simulate``'s, talking to a policy learned from the STAR task's
transcripts (all of them: the richer the policy, the more varied the log). Each size is
synthesized (``dmpl synth --seed 0``) in a fresh child process, so that its peak resident
memory (``getrusage``: the process, plus the largest of the chains' worker processes) is its own; the held-out quality is the teacher-forced accuracy and
alignment (mean, and the median beside it) of the learned policy on 200 other simulated
conversations (another seed).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dmpl_core import load_program
from dmpl_core.synthesis import (
    PolicyReplayer,
    TranscriptFiles,
    evaluate,
    load_transcripts,
    synthesize,
)
from dmpl_core.synthesis.simulate import simulate

HELD_OUT = 200


def _write(program: object, n: int, seed: int, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", encoding="utf-8") as out:
        for t in simulate(program, n, seed=seed):
            out.write(json.dumps(t.to_json(), ensure_ascii=False) + "\n")


def _cpu() -> float:
    """CPU seconds of this process and its finished children (the chains' workers)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _child(data: Path, policy: Path) -> None:
    """Synthesize in this process and print its figures as one JSON line."""
    t0, c0 = time.perf_counter(), _cpu()
    # read as `dmpl synth` reads it: a stream, the file read again on each pass
    result = synthesize(TranscriptFiles([data]), seed=0)
    seconds, cpu = time.perf_counter() - t0, _cpu() - c0
    policy.write_text(json.dumps(result.document), encoding="utf-8")
    # KiB on Linux; the chains' worker processes (if any) count as well, the largest of them
    peak = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
            + resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss) / 1024
    print(json.dumps({"seconds": seconds, "cpu": cpu, "peak_mib": peak, "rules": result.report["rules"],
                      "distinct": result.report.get("distinct_paths")}))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("star_task", type=Path, nargs="?")
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000])
    ap.add_argument("--big", action="store_true", help="add 10 000 transcripts")
    ap.add_argument("--workdir", type=Path, default=None)
    ap.add_argument("--child", nargs=2, type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(*args.child)
        return
    if args.star_task is None:
        ap.error("give a STAR task folder (train and test transcripts)")
    work = args.workdir or Path(tempfile.mkdtemp(prefix="dmpl-scale-"))
    learned = synthesize(load_transcripts([args.star_task]), seed=0).document
    program = load_program(learned)
    held_out = work / "held-out" / "simulated.jsonl"
    if not held_out.exists():
        _write(program, HELD_OUT, 1_000_003, held_out)
    test = load_transcripts([held_out])
    sizes = list(args.sizes) + ([10_000] if args.big else [])
    print(f"{'transcripts':>11} {'simulate':>9} {'synth':>8} {'cpu':>8} {'peak MiB':>9} {'rules':>6} "
          f"{'paths':>6} {'held-out acc':>12} {'aln':>7} {'median':>7} {'load':>5}")
    for n in sizes:
        data = work / f"n{n}" / "simulated.jsonl"
        t0 = time.perf_counter()
        if not data.exists():
            _write(program, n, 7, data)
        made = time.perf_counter() - t0
        policy = work / f"n{n}" / "policy.json"
        out = subprocess.run([sys.executable, __file__, "--child", str(data), str(policy)],
                             check=True, capture_output=True, text=True)
        fig = json.loads(out.stdout.strip().splitlines()[-1])
        report = evaluate(PolicyReplayer(load_program(json.loads(policy.read_text()))), test)
        summary = report["summary"]
        # the mean alignment is the metric; the median beside it shows whether a few
        # transcripts (a policy repeating an act far longer than the log) move it
        aligns = sorted(e["alignment"] for e in report["transcripts"] if e["alignment"] is not None)
        median = aligns[len(aligns) // 2] if aligns else 0.0
        print(f"{n:>11} {made:>8.1f}s {fig['seconds']:>7.1f}s {fig['cpu']:>7.1f}s {fig['peak_mib']:>9.0f} "
              f"{fig['rules']:>6} {fig['distinct'] or '-':>6} {summary['accuracy']:>12.3f} "
              f"{summary['alignment']:>+7.3f} {median:>+7.3f} {os.getloadavg()[0]:>5.1f}", flush=True)


if __name__ == "__main__":
    main()
