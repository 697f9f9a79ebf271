"""Benchmark the default NLU: build time and per-utterance classification time.

Prints medians for a synthetic table of 100 intents x 10 examples (and the cost of the first
scikit-learn import, paid once per process). Run: .venv/bin/python bench/nlu_bench.py
[--embedding W]: with a weight, the classifier blends the sentence-embedding reader (the
``embeddings`` extra), and the first build includes loading its model.
"""

from __future__ import annotations

import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dmpl_core.nlu import ExampleClassifier

_WORDS = (
    "cake", "cookie", "cupcake", "chocolate", "vanilla", "lemon", "sponge", "layer", "please",
    "want", "would", "like", "some", "yes", "no", "maybe", "planet", "jupiter", "saturn", "mars",
    "order", "pay", "card", "cancel", "help", "price", "delivery", "tomorrow", "today",
    "birthday", "sugar", "flavor", "small", "large", "box", "gift", "name", "phone", "address",
    "time", "store", "open", "close", "hours", "thanks", "bye", "hello", "again", "change",
    "mind",
)


def _table(n_intents: int, n_examples: int, rng: random.Random) -> dict[str, list[str]]:
    return {
        f"intent.{i:03d}": [" ".join(rng.choices(_WORDS, k=rng.randint(2, 7)))
                            for _ in range(n_examples)]
        for i in range(n_intents)
    }


def _median_ms(samples: list[float]) -> float:
    return statistics.median(samples) * 1000.0


def main() -> None:
    weight = float(sys.argv[sys.argv.index("--embedding") + 1]) if "--embedding" in sys.argv else 0.0
    rng = random.Random(0)
    t0 = time.perf_counter()
    ExampleClassifier({"warm.up": ["import scikit-learn once"]}, embedding_weight=weight)
    first = time.perf_counter() - t0

    table = _table(100, 10, rng)
    builds, build_cpu = [], []
    for _ in range(7):
        t0, c0 = time.perf_counter(), time.process_time()
        clf = ExampleClassifier(table, embedding_weight=weight)
        builds.append(time.perf_counter() - t0)
        build_cpu.append(time.process_time() - c0)

    queries = [" ".join(rng.choices(_WORDS, k=rng.randint(1, 8))) + rng.choice(["", "!", " plz"])
               for _ in range(2000)]
    exact = [examples[0] for examples in table.values()] * 5
    fuzzy_times = []
    c0 = time.process_time()
    for q in queries:
        t0 = time.perf_counter()
        clf.classify(q)
        fuzzy_times.append(time.perf_counter() - t0)
    fuzzy_cpu = (time.process_time() - c0) / len(queries)
    exact_times = []
    for q in exact:
        t0 = time.perf_counter()
        clf.classify(q)
        exact_times.append(time.perf_counter() - t0)

    p95 = sorted(fuzzy_times)[int(0.95 * len(fuzzy_times))]
    print(f"NLU (ExampleClassifier, embedding weight {weight:g}), 100 intents x 10 examples  "
          "(wall clock; CPU time in brackets)")
    print(f"  first build incl. scikit-learn import: {first * 1000.0:8.1f} ms")
    print(f"  build, median of {len(builds)}:               {_median_ms(builds):8.2f} ms"
          f"  [{_median_ms(build_cpu):.2f} ms]")
    print(f"  classify by similarity, median of {len(queries)}: {_median_ms(fuzzy_times):.3f} ms"
          f"  p95 {p95 * 1000.0:.3f} ms  [mean {fuzzy_cpu * 1000.0:.3f} ms]")
    print(f"  classify an exact example, median of {len(exact)}: {_median_ms(exact_times):.4f} ms")


if __name__ == "__main__":
    main()
