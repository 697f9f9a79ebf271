"""Chat load against a real server process on loopback (SQLite), with its floor.

For 1, 8, 32 and 128 concurrent sessions running multi-turn dialogues (planet
trivia and the cake vendor; a turn is a session start or an input) it prints turns
per second, p50/p95/p99 latency and the server's peak memory, beside the same
figures for a bare FastAPI endpoint that writes one SQLite row per request (the
floor), driven by the same client at the same concurrency (a standard-library HTTP/1.1
client, ``bench/_client.py``: httpx needed much of the second core itself). Two modes:

- closed loop: each session sends its next input as soon as the answer came. The
  server is saturated at every level, so the mean latency is concurrency /
  throughput (Little's law), for the floor as much as for us: the ``n/tput`` column
  shows it beside the measured mean.
- paced: each simulated user waits a think time between inputs (uniform around
  ``--think-ms``, like a person typing); latencies are then response times at a load
  the server can carry, which is where latency targets mean something.

Then barge-in: ack-mode cake-vendor sessions whose every input arrives while the
previous turn's acts are pending; the figure is from sending the barging input to
the answer that carries the ``cancelled`` event and the first new act (the turn
commits both at once), closed loop and paced, for 1 and 32 users driven like the levels
(split over the client processes, one connection each, starts spread by a think time).
Every request loop is bounded in count and time and talks only to 127.0.0.1.

    python bench/chat_load.py [--seconds 4] [--levels 1,8,32,128] [--think-ms 200]
                              [--modes closed,paced,barge]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import secrets
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from _client import Connection, Response, get_json
from _proc import cpu_seconds, free_port, memory_mib

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "dmpl_core" / "examples"
DIALOGUES = {
    "planet_trivia": ["mars", "is it saturn?", "jupiter"],
    "cake_vendor": ["hi", "I'd like a cake", "no", "no", "sponge", "chocolate", "bye"],
}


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
            get_json(url + "/healthz", timeout=1)
            return
        except OSError:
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

async def post(c: Connection, path: str, body: dict[str, Any]) -> Response:
    """POST (retried once on a connection the server closed as idle: keep-alive race)."""
    return await c.post(path, body)


THINK_S = 0.0  # mean think time between a user's inputs (paced mode); 0: closed loop


async def think(rng: random.Random) -> None:
    if THINK_S > 0:
        await asyncio.sleep(rng.uniform(0.5, 1.5) * THINK_S)


async def dialogue_worker(c: Connection, policies: dict[str, int], stop: float,
                          lat: list[float], k: int) -> None:
    names = list(DIALOGUES)
    rng = random.Random(k)
    n = k
    await think(rng)  # users do not all start at once
    while time.monotonic() < stop:
        name = names[n % len(names)]
        n += 1
        t = time.perf_counter()
        r = await post(c, "/api/sessions", {"policy_id": policies[name], "seed": n})
        lat.append(time.perf_counter() - t)  # the start is a turn too: it says the opening acts
        sid = r.json()["id"]
        for text in DIALOGUES[name]:
            await think(rng)
            if time.monotonic() >= stop:
                return
            t = time.perf_counter()
            r = await post(c, f"/api/sessions/{sid}/input", {"text": text})
            lat.append(time.perf_counter() - t)
            if r.status_code != 200 or r.json()["status"] == "ended":
                break
        await think(rng)


async def floor_worker(c: Connection, stop: float, lat: list[float], k: int) -> None:
    rng = random.Random(k)
    i = 0
    await think(rng)
    while time.monotonic() < stop:
        i += 1
        t = time.perf_counter()
        await post(c, "/turn", {"sender": k, "text": f"m{i}"})
        lat.append(time.perf_counter() - t)
        await think(rng)


async def run_level(url: str, n: int, seconds: float, work: Any) -> tuple[float, list[float]]:
    # One connection per simulated user, as browsers are; the standard-library client
    # (``_client``), since httpx's own CPU capped the floor it measured.
    clients = [Connection(url, HEADERS) for _ in range(n)]
    try:
        warm: list[float] = []
        await asyncio.gather(*(work(c, time.monotonic() + 0.5, warm, k)
                               for k, c in enumerate(clients)))
        lat: list[float] = []
        t0 = time.monotonic()
        await asyncio.gather(*(work(c, t0 + seconds, lat, k) for k, c in enumerate(clients)))
        elapsed = time.monotonic() - t0
    finally:
        await asyncio.gather(*(c.aclose() for c in clients))
    return len(lat) / elapsed, lat


async def barge_worker(c: Connection, policy: int, stop: float, lat: list[float],
                       k: int) -> None:
    """An ack-mode cake-vendor session: acts stay pending, so every next input barges in.
    Records the time to the answer carrying the cancellation and the first new act."""
    rng = random.Random(k)
    await think(rng)
    sid: str | None = None
    i = 0
    while time.monotonic() < stop:
        if sid is None:
            r = await post(c, "/api/sessions", {"policy_id": policy, "ack": True, "seed": k})
            sid, i = r.json()["id"], 0
        await think(rng)
        if time.monotonic() >= stop:
            return
        t = time.perf_counter()
        r = await post(c, f"/api/sessions/{sid}/input", {"text": f"what flavors {i}"})
        dt = time.perf_counter() - t
        i += 1
        if r.status_code != 200:
            sid = None
            continue
        body = r.json()
        events = body["events"]
        if events and events[0]["type"] == "cancelled" and any(
                e["type"] == "act" for e in events):
            lat.append(dt)
        if body["status"] == "ended":
            sid = None


def run_level_procs(url: str, n: int, seconds: float, kind: str, policies: dict[str, int],
                    procs: int) -> tuple[float, list[float]]:
    """The level's sessions split over ``procs`` client processes (one client process
    saturates near 100 sessions here), throughputs summed, latencies pooled."""
    parts = [n // procs + (1 if i < n % procs else 0) for i in range(procs)]
    children = [
        subprocess.Popen(
            [sys.executable, __file__, "--client", url, kind, str(k), str(seconds),
             json.dumps(policies), str(THINK_S)],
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


def client_main(url: str, kind: str, n: int, seconds: float, policies: dict[str, int],
                think_s: float) -> None:
    global THINK_S
    HEADERS["Authorization"] = os.environ["BENCH_AUTH"]
    THINK_S = think_s

    def work(c: Connection, stop: float, lat: list[float], k: int) -> Any:
        if kind == "barge":
            return barge_worker(c, policies["cake"], stop, lat, k)
        return dialogue_worker(c, policies, stop, lat, k)

    tps, lat = asyncio.run(run_level(url, n, seconds, floor_worker if kind == "floor" else work))
    print(json.dumps({"tps": tps, "lat": lat}))


HEADERS: dict[str, str] = {}


def fmt(lat: list[float]) -> str:
    return " / ".join(f"{pct(lat, q) * 1000:.1f}" for q in (50, 95, 99))


def mean_ms(lat: list[float]) -> float:
    return 1000 * sum(lat) / len(lat) if lat else float("nan")


def run_mode(title: str, levels: list[int], args: argparse.Namespace, urls: tuple[str, str],
             policies: dict[str, int], server_pid: int, floor_pid: int) -> None:
    """One table: per level, our figures beside the floor's."""
    print(f"\n{title}")
    print(f"{'sessions':>8} {'turns/s':>8} {'floor/s':>8} {'ratio':>6}  "
          f"{'p50 / p95 / p99 ms':>22} {'mean':>6} {'n/tput':>6}  "
          f"{'floor p50 / p95 / p99':>22} {'mean':>6} {'n/tput':>6}  "
          f"{'CPU ms/turn':>11} {'floor':>5}  peak MiB")
    for n in levels:
        procs = max(1, min(args.client_procs, n))
        # CPU per turn does not move with the machine's other load as throughput does.
        # It spans the 0.5 s warm-up too, counted at the measured rate.
        cpu = cpu_seconds(server_pid)
        tps, lat = run_level_procs(urls[0], n, args.seconds, "server", policies, procs)
        cpu = (cpu_seconds(server_pid) - cpu) / (tps * (args.seconds + 0.5))
        fcpu = cpu_seconds(floor_pid)
        ftps, flat = run_level_procs(urls[1], n, args.seconds, "floor", policies, procs)
        fcpu = (cpu_seconds(floor_pid) - fcpu) / (ftps * (args.seconds + 0.5))
        print(f"{n:>8} {tps:>8.1f} {ftps:>8.1f} {tps / ftps:>6.0%}  {fmt(lat):>22} "
              f"{mean_ms(lat):>6.1f} {1000 * n / tps:>6.1f}  {fmt(flat):>22} "
              f"{mean_ms(flat):>6.1f} {1000 * n / ftps:>6.1f}  "
              f"{1000 * cpu:>11.2f} {1000 * fcpu:>5.2f}  "
              f"{memory_mib(server_pid):6.1f}", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--levels", default="1,8,32,128")
    ap.add_argument("--dialogues", default=",".join(DIALOGUES),
                    help="which dialogues to run (default: all)")
    ap.add_argument("--floor-server", nargs=2, metavar=("PORT", "DB"), help=argparse.SUPPRESS)
    ap.add_argument("--client-procs", type=int, default=2,
                    help="client processes that share the sessions of a level (default 2)")
    ap.add_argument("--think-ms", type=float, default=200.0,
                    help="mean think time of a paced user (default 200)")
    ap.add_argument("--modes", default="closed,paced,barge",
                    help="any of closed, paced and barge (barge-in), comma-separated")
    ap.add_argument("--client", nargs=6, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.client:
        url, kind, n, seconds, pol, think_s = args.client
        client_main(url, kind, int(n), float(seconds), json.loads(pol), float(think_s))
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
    # A closed-loop session sends far more than a person's 20 inputs a second; the token's
    # holder is not limited in session starts, and the live-session cap is the default's.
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
        listed = get_json(url + "/api/policies", HEADERS)
        ids = {p["name"]: p["id"] for p in listed}
        policies = {key: next(v for n, v in ids.items() if n.lower().startswith(key.split("_")[0]))
                    for key in DIALOGUES}

        print(f"chat load, {args.seconds:.0f} s per level, server on SQLite, "
              f"{os.cpu_count()} cores, up to {args.client_procs} client processes; "
              "latencies in ms")
        global THINK_S
        modes = args.modes.split(",")
        if "closed" in modes:
            THINK_S = 0.0
            run_mode("closed loop (no think time)", levels, args, (url, furl), policies,
                     server.pid, floor.pid)
        if "paced" in modes:
            THINK_S = args.think_ms / 1000
            run_mode(f"paced (think time {args.think_ms * 0.5:.0f}-{args.think_ms * 1.5:.0f} ms)",
                     levels, args, (url, furl), policies, server.pid, floor.pid)
        if "barge" not in modes:
            return 0
        cake: int = next(v for k, v in ids.items() if k.lower().startswith("cake"))
        print("\nbarge-in (input while acts are pending -> cancelled + first new act), "
              "p50 / p95 / p99 ms")
        for think_s, label in ((0.0, "closed loop"), (args.think_ms / 1000, "paced")):
            THINK_S = think_s
            for n in (1, 32):
                _tps, blat = run_level_procs(url, n, args.seconds, "barge", {"cake": cake},
                                             args.client_procs)
                print(f"  {label:>11}, {n:>3} sessions ({len(blat)} cancellations): "
                      f"{fmt(blat)}", flush=True)
        print(f"server peak memory {memory_mib(server.pid):.1f} MiB (VmHWM)")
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
