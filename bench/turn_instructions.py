"""Instructions per chat turn in process, counted by callgrind: a figure that does not move
with the machine's hour.

This machine's speed changes by half within a sitting (``README.md``, twelfth session), so a
change to the turn path worth 10 % is lost in the spread of ``turn_path.py``'s milliseconds.
valgrind's callgrind counts the instructions the interpreter executes instead, the same for
the same code and inputs whatever else runs. Each checkout is run twice under it, ``turn_path.py``
at a small and a large number of turns, and the difference of the two totals over the
difference of their turns is the steady turn's cost: the imports, the app's start and the
first sessions (which compile and warm the caches) cancel out. All the runs go at once, one
per core; a run takes a few minutes.

    python bench/turn_instructions.py [CHECKOUT ...] [--path input] [--turns 150,450]

With no checkout it measures this one; give two (``git worktree add ../base main``, say)
to compare them, the first as the baseline.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_IREFS = re.compile(r"I\s+refs:\s+([\d,]+)")
_TURNS = re.compile(r"; (\d+) turns in all\)")


def count(checkout: Path, path: str, turns: int, out_dir: Path) -> tuple[int, int]:
    """(instructions, turns) of one ``turn_path.py`` run of ``checkout`` under callgrind."""
    log = out_dir / f"{checkout.name}-{turns}.log"
    run = subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={log.with_suffix('.out')}",
         sys.executable, str(checkout / "bench" / "turn_path.py"), "--paths", path,
         "--turns", str(turns), "--repeat", "1"],
        capture_output=True, text=True, check=False,
        env={**os.environ, "PYTHONPATH": str(checkout), "PYTHONDONTWRITEBYTECODE": "1"},
    )
    log.write_text(run.stdout + run.stderr)
    irefs = _IREFS.search(run.stderr)
    done = _TURNS.search(run.stdout)
    if run.returncode != 0 or irefs is None or done is None:
        raise SystemExit(f"{checkout}: turn_path.py under callgrind failed (log: {log})")
    return int(irefs.group(1).replace(",", "")), int(done.group(1))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("checkouts", nargs="*", type=Path, default=[ROOT])
    ap.add_argument("--path", default="input", choices=["input", "channel", "long"])
    ap.add_argument("--turns", default="150,450", help="the small and the large run")
    a = ap.parse_args()
    if shutil.which("valgrind") is None:
        raise SystemExit("valgrind is not installed (Debian: apt-get install valgrind)")
    small, large = (int(t) for t in a.turns.split(","))
    checkouts = [c.resolve() for c in a.checkouts]
    with tempfile.TemporaryDirectory(prefix="dmpl-turn-instructions-") as tmp:
        runs = [(c, n) for c in checkouts for n in (small, large)]
        with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
            counted = list(pool.map(lambda r: count(r[0], a.path, r[1], Path(tmp)), runs))
    print(f"instructions per {a.path}-path turn in process (callgrind, the difference of "
          f"{small} and {large} turns a round)")
    first = None
    for i, checkout in enumerate(checkouts):
        (i1, t1), (i2, t2) = counted[2 * i], counted[2 * i + 1]
        per_turn = (i2 - i1) / (t2 - t1)
        first = first or per_turn
        print(f"  {checkout.name:20s} {per_turn / 1e6:7.3f} M  ({per_turn / first:.3f} of the first)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
