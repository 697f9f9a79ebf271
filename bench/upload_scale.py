"""A log-sized transcript upload through the service: wall time, the server's CPU time and
peak memory, and a synthesis job's reading of the set.

    python bench/upload_scale.py FILE.jsonl [--job | --learn TEST.jsonl] [--port 8765]

Starts ``dmpl serve`` on a fresh SQLite file with limits raised for the file, uploads it as
one multipart file (httpx streams it from disk), and reads the server's peak resident memory
(``VmHWM``) and CPU time from ``/proc`` before and after. With ``--job``, a synthesis job
with 1 iteration is started on the set and followed until it leaves "reading transcripts",
and the worker's peak memory while it read is printed (the job is then cancelled). With
``--learn TEST.jsonl``, that file is uploaded as a second set and a whole job (default
options) runs on the first, scored on it: its time, the worker's peak memory and the scores.
The server has one job worker with its chains serial (``DMPL_SYNTHESIS_WORKERS`` and
``DMPL_SYNTH_WORKERS`` 1), so the peak is one process's.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

TOKEN = "bench-upload-token"


def _proc(pid: int) -> tuple[float, float]:
    """(peak RSS in MiB, CPU seconds) of a process."""
    hwm = 0.0
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            hwm = int(line.split()[1]) / 1024
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    ticks = os.sysconf("SC_CLK_TCK")
    return hwm, (int(fields[11]) + int(fields[12])) / ticks


def _children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(stat[1]) == pid:
                out.append(int(p.name))
    return out


def _worker_peak(server: int, peak: float) -> float:
    for kid in _children(server):
        with contextlib.suppress(OSError):  # it may have ended meanwhile
            peak = max(peak, _proc(kid)[0])
    return peak


def _learn(c: httpx.Client, server: int, set_id: int, test: Path) -> None:
    """A whole job on ``set_id``, scored on ``test`` (uploaded as a set of its own)."""
    with test.open("rb") as f:
        r = c.post("/api/transcripts", data={"name": "test"},
                   files=[("files", (test.name, f, "application/x-ndjson"))])
    r.raise_for_status()
    job = c.post("/api/synthesis", json={"transcript_set_id": set_id, "seed": 0,
                                         "test_set_id": r.json()["id"]})
    job.raise_for_status()
    t0, peak = time.perf_counter(), 0.0
    while True:
        peak = _worker_peak(server, peak)
        state = c.get(f"/api/synthesis/{job.json()['id']}").json()
        if state["status"] not in ("queued", "running"):
            break
        time.sleep(0.5)
    scores = {s["name"]: round(s["synthesized"], 3)
              for s in (state.get("result") or {}).get("scores", [])}
    print(f"job {state['status']} in {time.perf_counter() - t0:.1f} s (worker peak RSS "
          f"{peak:.0f} MiB); scored on {test.name}: {scores}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("file", type=Path)
    ap.add_argument("--port", type=int, default=8765)
    ap.add_argument("--job", action="store_true")
    ap.add_argument("--learn", type=Path, metavar="TEST", help="a whole job, scored on TEST")
    args = ap.parse_args()
    size = args.file.stat().st_size + (args.learn.stat().st_size if args.learn else 0)
    work = Path(tempfile.mkdtemp(prefix="dmpl-upload-"))
    env = {**os.environ, "DMPL_API_TOKEN": TOKEN, "DMPL_MAX_TRANSCRIPT_BYTES": str(size + 1),
           "DMPL_MAX_TRANSCRIPT_TURNS": "10000000", "DMPL_UPLOADS_PER_MINUTE": "0",
           "DMPL_SYNTHESIS_WORKERS": "1", "DMPL_SYNTH_WORKERS": "1"}
    server = subprocess.Popen([sys.executable, "-m", "dmpl_core.cli", "serve", "--port",
                               str(args.port), "--db", f"sqlite:///{work / 'bench.db'}"],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    base = f"http://127.0.0.1:{args.port}"
    headers = {"Authorization": f"Bearer {TOKEN}"}
    try:
        with httpx.Client(base_url=base, headers=headers, timeout=600) as c:
            for _ in range(300):
                try:
                    if c.get("/healthz").status_code == 200:
                        break
                except httpx.TransportError:
                    time.sleep(0.2)
            rss0, cpu0 = _proc(server.pid)
            t0 = time.perf_counter()
            with args.file.open("rb") as f:
                r = c.post("/api/transcripts", data={"name": "log"},
                           files=[("files", (args.file.name, f, "application/x-ndjson"))])
            wall = time.perf_counter() - t0
            rss1, cpu1 = _proc(server.pid)
            r.raise_for_status()
            made = r.json()
            print(f"upload {size / 1e6:.1f} MB, {made['count']} transcripts, {made['turns']} "
                  f"turns: wall {wall:.1f} s, server CPU {cpu1 - cpu0:.1f} s, server peak RSS "
                  f"{rss0:.0f} → {rss1:.0f} MiB (load {os.getloadavg()[0]:.1f})")
            if args.learn:
                _learn(c, server.pid, made["id"], args.learn)
            if not args.job:
                return
            job = c.post("/api/synthesis", json={"transcript_set_id": made["id"],
                                                 "options": {"iterations": 1, "chains": 1}})
            job.raise_for_status()
            job_id = job.json()["id"]
            t0 = time.perf_counter()
            seen: list[str] = []
            peak = 0.0
            while True:
                state = c.get(f"/api/synthesis/{job_id}").json()
                peak = _worker_peak(server.pid, peak)
                if state["message"] and (not seen or seen[-1] != state["message"]):
                    seen.append(state["message"])
                if state["status"] != "running" and state["status"] != "queued":
                    break
                if state["message"] and not state["message"].startswith(("reading", "waiting")):
                    break
                time.sleep(0.1)
            print(f"job read the set in {time.perf_counter() - t0:.1f} s (worker peak RSS "
                  f"{peak:.0f} MiB); messages: {seen[:3]} … {seen[-2:]}")
            c.delete(f"/api/synthesis/{job_id}")
    finally:
        server.terminate()
        server.wait(30)


if __name__ == "__main__":
    main()
