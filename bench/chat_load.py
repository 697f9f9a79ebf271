"""Chat load against a real server process on loopback (SQLite), with its floor.

For 1, 8, 32 and 128 concurrent sessions running multi-turn dialogues (planet
trivia and the cake vendor; a turn is a session start or an input) it prints turns
per second, p50/p95/p99 latency and
the server's peak memory; then the same client and concurrency against a bare
FastAPI endpoint that writes one SQLite row per request (the floor); then the
barge-in latency (an input arriving while acts are pending → the cancellation
and the first new act). Every request loop is bounded in count and time and
talks only to 127.0.0.1.

    python bench/chat_load.py [--seconds 4] [--levels 1,8,32,128]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import secrets
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "dmpl_core" / "examples"
DIALOGUES = {
    "planet_trivia": ["mars", "is it saturn?", "jupiter"],
    "cake_vendor": ["hi", "I'd like a cake", "no", "no", "sponge", "chocolate", "bye"],
}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def peak_rss_mib(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def pct(xs: list[float], q: float) -> float:
    if not xs:
        return float("nan")
    xs = sorted(xs)
    return xs[min(len(xs) - 1, round(q / 100 * (len(xs) - 1)))]


def wait_up(url: str, proc: subprocess.Popen[bytes]) -> None:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"server exited with {proc.returncode}")
        try:
            if httpx.get(url + "/healthz", timeout=1).status_code == 200:
                return
        except httpx.HTTPError:
            time.sleep(0.1)
    raise SystemExit("server did not come up")


# -- the floor: one SQLite row per request ------------------------------------------------

def floor_app(db_path: str) -> Any:
    from fastapi import FastAPI

    app = FastAPI()
    conn = sqlite3.connect(db_path, check_same_thread=False, isolation_level=None)
    conn.execute("PRAGMA journal_mode=WAL")
    conn.execute("PRAGMA synchronous=NORMAL")
    conn.execute("CREATE TABLE IF NOT EXISTS hits (id INTEGER PRIMARY KEY, body TEXT)")
    lock = asyncio.Lock()

    @app.post("/turn")
    async def turn(body: dict[str, Any]) -> dict[str, Any]:
        async with lock:
            cur = conn.execute("INSERT INTO hits (body) VALUES (?)", (str(body),))
        return {"id": cur.lastrowid, "events": []}

    @app.get("/healthz")
    async def healthz() -> dict[str, str]:
        return {"status": "ok"}

    return app


# -- clients ---------------------------------------------------------------------------------

async def post(c: httpx.AsyncClient, path: str, body: dict[str, Any]) -> httpx.Response:
    """POST, retried once on a connection the server closed as idle (keep-alive race)."""
    try:
        return await c.post(path, json=body)
    except (httpx.ReadError, httpx.RemoteProtocolError):
        return await c.post(path, json=body)


async def dialogue_worker(c: httpx.AsyncClient, policies: dict[str, int], stop: float,
                          lat: list[float], k: int) -> None:
    names = list(DIALOGUES)
    n = k
    while time.monotonic() < stop:
        name = names[n % len(names)]
        n += 1
        t = time.perf_counter()
        r = await post(c, "/api/sessions", {"policy_id": policies[name], "seed": n})
        lat.append(time.perf_counter() - t)  # the start is a turn too: it says the opening acts
        sid = r.json()["id"]
        for text in DIALOGUES[name]:
            if time.monotonic() >= stop:
                return
            t = time.perf_counter()
            r = await post(c, f"/api/sessions/{sid}/input", {"text": text})
            lat.append(time.perf_counter() - t)
            if r.status_code != 200 or r.json()["status"] == "ended":
                break


async def floor_worker(c: httpx.AsyncClient, stop: float, lat: list[float], k: int) -> None:
    i = 0
    while time.monotonic() < stop:
        i += 1
        t = time.perf_counter()
        await post(c, "/turn", {"sender": k, "text": f"m{i}"})
        lat.append(time.perf_counter() - t)


async def run_level(url: str, n: int, seconds: float, work: Any) -> tuple[float, list[float]]:
    limits = httpx.Limits(max_connections=n + 8, max_keepalive_connections=n + 8)
    async with httpx.AsyncClient(base_url=url, headers=HEADERS, timeout=60, limits=limits) as c:
        warm: list[float] = []
        await asyncio.gather(*(work(c, time.monotonic() + 0.5, warm, k) for k in range(n)))
        lat: list[float] = []
        t0 = time.monotonic()
        await asyncio.gather(*(work(c, t0 + seconds, lat, k) for k in range(n)))
        elapsed = time.monotonic() - t0
    return len(lat) / elapsed, lat


def run_level_procs(url: str, n: int, seconds: float, kind: str, policies: dict[str, int],
                    procs: int) -> tuple[float, list[float]]:
    """The level's sessions split over ``procs`` client processes (one client process
    saturates near 100 sessions here), throughputs summed, latencies pooled."""
    parts = [n // procs + (1 if i < n % procs else 0) for i in range(procs)]
    children = [
        subprocess.Popen(
            [sys.executable, __file__, "--client", url, kind, str(k), str(seconds),
             json.dumps(policies)],
            stdout=subprocess.PIPE, env={**os.environ, "BENCH_AUTH": HEADERS["Authorization"]})
        for k in parts if k
    ]
    tps, lat = 0.0, []
    for child in children:
        out, _ = child.communicate(timeout=seconds + 120)
        got = json.loads(out)
        tps += got["tps"]
        lat += got["lat"]
    return tps, lat


def client_main(url: str, kind: str, n: int, seconds: float, policies: dict[str, int]) -> None:
    HEADERS["Authorization"] = os.environ["BENCH_AUTH"]

    def work(c: httpx.AsyncClient, stop: float, lat: list[float], k: int) -> Any:
        return dialogue_worker(c, policies, stop, lat, k)

    tps, lat = asyncio.run(run_level(url, n, seconds, work if kind == "server" else floor_worker))
    print(json.dumps({"tps": tps, "lat": lat}))


async def barge_in(url: str, policy: int, n: int, rounds: int) -> list[float]:
    """Sessions in ack mode: acts stay pending, so every next input barges in."""
    lat: list[float] = []
    limits = httpx.Limits(max_connections=n + 8)
    async with httpx.AsyncClient(base_url=url, headers=HEADERS, timeout=60, limits=limits) as c:

        async def one(k: int) -> None:
            sid = (await post(c, "/api/sessions", {"policy_id": policy, "ack": True,
                                                   "seed": k})).json()["id"]
            for i in range(rounds):
                t = time.perf_counter()
                r = await post(c, f"/api/sessions/{sid}/input", {"text": f"what flavors {i}"})
                dt = time.perf_counter() - t
                events = r.json().get("events", [])
                if events and events[0]["type"] == "cancelled" and any(
                        e["type"] == "act" for e in events):
                    lat.append(dt)

        await asyncio.gather(*(one(k) for k in range(n)))
    return lat


HEADERS: dict[str, str] = {}


def fmt(lat: list[float]) -> str:
    return " ".join(f"p{q}={pct(lat, q) * 1000:6.1f}ms" for q in (50, 95, 99))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--levels", default="1,8,32,128")
    ap.add_argument("--dialogues", default=",".join(DIALOGUES),
                    help="which dialogues to run (default: all)")
    ap.add_argument("--floor-server", nargs=2, metavar=("PORT", "DB"), help=argparse.SUPPRESS)
    ap.add_argument("--client-procs", type=int, default=2,
                    help="client processes that share the sessions of a level (default 2)")
    ap.add_argument("--client", nargs=5, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.client:
        url, kind, n, seconds, pol = args.client
        client_main(url, kind, int(n), float(seconds), json.loads(pol))
        return 0
    if args.floor_server:
        import uvicorn

        uvicorn.run(floor_app(args.floor_server[1]), host="127.0.0.1",
                    port=int(args.floor_server[0]), log_level="warning")
        return 0

    levels = [int(x) for x in args.levels.split(",")]
    for name in list(DIALOGUES):
        if name not in args.dialogues.split(","):
            del DIALOGUES[name]
    token = secrets.token_urlsafe(16)
    HEADERS["Authorization"] = f"Bearer {token}"
    tmp = Path(tempfile.mkdtemp(prefix="dmpl-bench-"))
    env = {**os.environ, "DMPL_API_TOKEN": token, "DMPL_INPUTS_PER_SECOND": "100000",
           "DMPL_INPUT_BURST": "100000"}
    port = free_port()
    files = [str(EXAMPLES / f"{name}.json") for name in ("planet_trivia", "cake_vendor")]
    server = subprocess.Popen(
        [sys.executable, "-m", "server", "serve", "--port", str(port), "--db",
         f"sqlite:///{tmp / 'bench.db'}", "--log-level", "warning", "--load", *files],
        cwd=ROOT, env=env)
    url = f"http://127.0.0.1:{port}"
    fport = free_port()
    floor = subprocess.Popen([sys.executable, __file__, "--floor-server", str(fport),
                              str(tmp / "floor.db")], cwd=ROOT, env=env)
    furl = f"http://127.0.0.1:{fport}"
    try:
        wait_up(url, server)
        wait_up(furl, floor)
        listed = httpx.get(url + "/api/policies", headers=HEADERS).json()
        ids = {p["name"]: p["id"] for p in listed}
        policies = {key: next(v for n, v in ids.items() if n.lower().startswith(key.split("_")[0]))
                    for key in DIALOGUES}

        print(f"chat load, {args.seconds:.0f} s per level, server on SQLite, "
              f"{os.cpu_count()} cores, up to {args.client_procs} client processes")
        print(f"{'sessions':>8} {'turns/s':>9} {'floor/s':>9} {'ratio':>6}  latency (server)"
              f"{'':28} latency (floor){'':26} peak MiB")
        for n in levels:
            procs = max(1, min(args.client_procs, n))
            tps, lat = run_level_procs(url, n, args.seconds, "server", policies, procs)
            ftps, flat = run_level_procs(furl, n, args.seconds, "floor", policies, procs)
            print(f"{n:>8} {tps:>9.1f} {ftps:>9.1f} {tps / ftps:>6.0%}  {fmt(lat)}   "
                  f"{fmt(flat)}   {peak_rss_mib(server.pid):6.1f}", flush=True)
        cake: int = next(v for k, v in ids.items() if k.lower().startswith("cake"))
        for n in (1, 32):
            blat = asyncio.run(barge_in(url, cake, n, 10))
            print(f"barge-in, {n} sessions ({len(blat)} cancellations): {fmt(blat)}")
        print(f"server peak memory {peak_rss_mib(server.pid):.1f} MiB (VmHWM)")
    finally:
        for p in (server, floor):
            p.terminate()
            try:
                p.wait(15)
            except subprocess.TimeoutExpired:
                p.kill()
    return 0


if __name__ == "__main__":
    sys.exit(main())
