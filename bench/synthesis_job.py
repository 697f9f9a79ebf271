"""A synthesis job through the service on a large stored set: upload, job time and the job
process's peak memory (issue 15: "no request holding the whole set in memory").

    python bench/synthesis_job.py TRAIN.jsonl TEST.jsonl [--port 8766]

Starts ``dmpl serve`` on loopback with a fresh SQLite database in a temporary folder (one
job worker, its chains serial, so the peak is one process's), uploads both files as two
sets, runs a job on the first scored on the second, and prints one JSON line: upload and job
seconds, the peak resident memory (``VmHWM``) of the server process and of its job worker,
and the scores.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

TOKEN = "bench-token"


def _children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                # the field after the command's closing parenthesis: state, then the parent
                if int((p / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(p.name))
            except (OSError, ValueError, IndexError):
                continue
    return out


def _peak_mib(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("train", type=Path)
    ap.add_argument("test", type=Path)
    ap.add_argument("--port", type=int, default=8766)
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="dmpl-job-")
    env = dict(os.environ, DMPL_API_TOKEN=TOKEN, DMPL_MAX_TRANSCRIPT_BYTES="1000000000",
               DMPL_MAX_TRANSCRIPT_TURNS="10000000", DMPL_SYNTHESIS_WORKERS="1",
               DMPL_SYNTH_WORKERS="1")
    server = subprocess.Popen(
        [sys.executable, "-m", "dmpl_core.cli", "serve", "--port", str(args.port),
         "--db", f"sqlite:///{work}/bench.db"], env=env, cwd=work, start_new_session=True,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    client = httpx.Client(base_url=f"http://127.0.0.1:{args.port}", timeout=600,
                          headers={"Authorization": f"Bearer {TOKEN}"})
    try:
        for _ in range(200):
            try:
                if client.get("/healthz").status_code == 200:
                    break
            except httpx.TransportError:
                time.sleep(0.1)
        started = time.perf_counter()
        ids = []
        for name, path in (("train", args.train), ("test", args.test)):
            with path.open("rb") as f:
                r = client.post("/api/transcripts", data={"name": name},
                                files={"files": (path.name, f)})
            r.raise_for_status()
            ids.append(r.json()["id"])
        uploaded = time.perf_counter() - started
        job = client.post("/api/synthesis", json={"transcript_set_id": ids[0],
                                                  "test_set_id": ids[1], "seed": 0}).json()["id"]
        started, worker = time.perf_counter(), 0.0
        while True:
            for pid in _children(server.pid):
                worker = max(worker, _peak_mib(pid))
            state = client.get(f"/api/synthesis/{job}").json()
            if state["status"] not in ("queued", "running"):
                break
            time.sleep(0.5)
        result = state.get("result") or {}
        print(json.dumps({"status": state["status"], "upload_s": round(uploaded, 1),
                          "job_s": round(time.perf_counter() - started, 1),
                          "server_peak_mib": round(_peak_mib(server.pid), 1),
                          "worker_peak_mib": round(worker, 1),
                          "scores": {s["name"]: round(s["synthesized"], 3)
                                     for s in result.get("scores", [])}}))
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(10)


if __name__ == "__main__":
    main()
