"""A hostile 300-byte draft (issue 12): one turn's time, peak RSS and retained RSS.

Each size runs in a fresh child process so that its peak RSS is its own. The child caps its
address space (``--cap-gb``, default 8) so that a regression cannot take the machine down.

    .venv/bin/python bench/hostile_alloc.py            # r = range 0 17000 and range 0 100000
    .venv/bin/python bench/hostile_alloc.py 6000       # one size
"""

from __future__ import annotations

import json
import subprocess
import sys

CHILD = r"""
import json, resource, sys, time
cap = int(float(sys.argv[2]) * 2**30)
resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
from dmpl_core import Session, load_program

def rss_kb() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0

n = int(sys.argv[1])
doc = {"dmpl": "1.0", "main": {"@do": [
    {"@set": "`r`", "val": ["range", 0, n]},
    {"@set": "`big`", "val": ["len", ["map", "enumFromTo", ["map", "-", "r", "r"], "r"]]},
    {"await": ["input"], "@pop": None},
]}}
s = Session(load_program(doc))
before = rss_kb()
t = time.perf_counter()
try:
    turn = s.start()
    events = [{k: e.get(k) for k in ("type", "code", "budget", "pointer", "at")} for e in turn.events]
except MemoryError:
    events = [{"type": "MemoryError (address-space cap)"}]
ms = (time.perf_counter() - t) * 1000
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"n": n, "ms": ms, "rss_before_mb": before / 1024, "peak_mb": peak / 1024,
                  "after_mb": rss_kb() / 1024, "events": events}))
"""


def run(n: int, cap_gb: float) -> dict[str, object]:
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(n), str(cap_gb)], capture_output=True, text=True, check=False
    )
    if out.returncode != 0:
        return {"n": n, "crashed": out.returncode, "stderr": out.stderr[-400:]}
    result: dict[str, object] = json.loads(out.stdout)
    return result


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    cap = 8.0
    for a in sys.argv[1:]:
        if a.startswith("--cap-gb="):
            cap = float(a.split("=", 1)[1])
    sizes = [int(a) for a in args] or [17_000, 100_000]
    print(f"{'range':>8} {'turn ms':>9} {'peak RSS MB':>12} {'RSS after MB':>13}  events")
    for n in sizes:
        r = run(n, cap)
        if "crashed" in r:
            print(f"{n:>8} crashed ({r['crashed']}): {r['stderr']}")
            continue
        print(
            f"{n:>8} {r['ms']:>9.1f} {r['peak_mb']:>12.1f} {r['after_mb']:>13.1f}  {json.dumps(r['events'])}"
        )


if __name__ == "__main__":
    main()
