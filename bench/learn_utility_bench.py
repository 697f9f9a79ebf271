"""Benchmark: learning a known utility from generated trajectories (semantics §6.4).

30 trajectories of 10 situations over 12 fluents, 3 of them relevant, later situations
preferred. Prints, per seed: learning time, wall and CPU (target < 5 s), the pursuit order, and the share of
held-out pairs (dense pairs of 30 held-out trajectories) the learned utility orders correctly
(target >= 95%). Run: .venv/bin/python bench/learn_utility_bench.py
"""

from __future__ import annotations

import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dmpl_core.learning import learn_utility, preferences_from_trajectories
from dmpl_core.learning._synthetic import RELEVANT, trajectories, true_utility


def _run(seed: int, dense: bool) -> tuple[float, float, float, list[str], int]:
    rng = random.Random(seed)
    train, held_out = trajectories(rng, 30), trajectories(rng, 30)
    pairs = preferences_from_trajectories(train, dense=dense)
    start, cpu = time.perf_counter(), time.process_time()
    learned = learn_utility(pairs)
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    test = [
        (a, b)
        for a, b in preferences_from_trajectories(held_out, dense=True)
        if true_utility(a) > true_utility(b)
    ]
    ordered = sum(learned.utility(a) > learned.utility(b) for a, b in test)
    return seconds, cpu, ordered / len(test), learned.pursuit_order, len(pairs)


def main() -> None:
    print(f"learned utility: 30 trajectories x 10 situations, 12 fluents, relevant {RELEVANT}")
    for dense in (True, False):
        kind = "dense" if dense else "sparse"
        times, cpus = [], []
        for seed in (1, 2, 3):
            seconds, cpu, accuracy, order, n = _run(seed, dense)
            times.append(seconds)
            cpus.append(cpu)
            first = "yes" if set(order[:3]) == set(RELEVANT) else "no"
            print(
                f"  {kind:6} seed {seed}: {n:5} pairs  {seconds:5.2f} s ({cpu:5.2f} s CPU)  held-out "
                f"ordered {100 * accuracy:5.1f}%  relevant first: {first}  order {order}"
            )
        print(
            f"  {kind:6} median learning time {statistics.median(times):.2f} s "
            f"({statistics.median(cpus):.2f} s CPU; target < 5 s)"
        )


if __name__ == "__main__":
    main()
