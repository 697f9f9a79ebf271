"""How soon `dmpl serve` answers: spawn to the first `/healthz` answer, polled every 10 ms.

Issue 11 asks for ready within 1.5 s of the start. Each start is a new process on
loopback with the chat benchmarks' greeter loaded (`--load`); the first start of a round
is on a new SQLite file, so it creates the schema (and imports Alembic), the others reuse
it, as a restarted service does. Printed per start: wall time to the first answer, the
server's CPU time (user + system, from /proc) by then, and its resident memory.

    python bench/ready.py [--rounds 3] [--starts 4] [--dmpl PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from _greeter import GREETER  # (bench/ is the script's folder)
from _proc import cpu_seconds, free_port, memory_mib


def start_once(dmpl: str, db: Path, policy: Path, timeout_s: float = 60.0) -> tuple[float, float, float]:
    """(seconds to the first answer, CPU seconds by then, resident MiB then)."""
    port = free_port()
    env = dict(os.environ, DMPL_API_TOKEN="bench-ready")
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [dmpl, "serve", "--host", "127.0.0.1", "--port", str(port), "--db", f"sqlite:///{db}",
         "--load", str(policy)],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"dmpl serve exited with {proc.returncode}")
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=1):
                    break
            except OSError:
                if time.perf_counter() - t0 > timeout_s:
                    raise RuntimeError("not ready") from None
                time.sleep(0.01)
        return time.perf_counter() - t0, cpu_seconds(proc.pid), memory_mib(proc.pid, "VmRSS")
    finally:
        proc.terminate()
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--starts", type=int, default=4, help="starts a round (the first migrates)")
    ap.add_argument("--dmpl", default=shutil.which("dmpl") or str(Path(sys.executable).parent
                                                                    / "dmpl"))
    a = ap.parse_args()
    first: list[float] = []
    again: list[float] = []
    print("start        ready s   CPU s   RSS MiB")
    for r in range(a.rounds):
        with tempfile.TemporaryDirectory(prefix="dmpl-ready-") as tmp:
            policy = Path(tmp) / "greeter.json"
            policy.write_text(json.dumps(GREETER))
            for k in range(a.starts):
                wall, cpu, rss = start_once(a.dmpl, Path(tmp) / "ready.db", policy)
                (first if k == 0 else again).append(wall)
                kind = "new file" if k == 0 else "existing"
                print(f"{r}.{k} {kind:9s} {wall:7.2f} {cpu:7.2f} {rss:9.0f}", flush=True)
    print(f"new file (migrates): median {statistics.median(first):.2f} s, "
          f"range {min(first):.2f}–{max(first):.2f} s")
    if again:
        print(f"existing database:   median {statistics.median(again):.2f} s, "
              f"range {min(again):.2f}–{max(again):.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
