"""The app's own CPU per chat turn: requests handed straight to the ASGI app, no HTTP server.

`chat_load.py` and `../shared/bench/service_vs_floor.py` measure the whole service, where
uvicorn's parsing, the socket writes and the kernel's loopback are most of the floor's cost
and vary with whatever else the machine runs. This drives the application alone, one turn
after another on one event loop (SQLite in a temporary directory, the turns durable as in
the service), and prints its CPU per turn, so that a change to the turn path can be
compared in seconds, alternating runs of two checkouts:

- channel: the Rasa REST channel with `../shared/bench/greeter.json`'s dialogue shape, a
  fresh sender every four messages (each sender's first message starts its session);
- input: `/api/sessions/{id}/input` with planet trivia and the cake vendor (a session
  start, then the dialogue's inputs), as `chat_load.py` sends them;
- long: the same input path with the greeter, whose dialogue never ends, in 20 sessions that
  each grow by ``turns / 20`` inputs a round: whether a turn costs more in a long conversation
  (each round's figure is for sessions that many inputs longer).

    python bench/turn_path.py [--turns 4000] [--repeat 3] [--paths channel,input,long]
                              [--senders 1] [--db URL]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import sys
import tempfile
import time
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _greeter import GREETER  # noqa: E402  (bench/ is the script's folder)

from server.app import create_app  # noqa: E402
from server.settings import Settings  # noqa: E402

TOKEN = "bench-token"
AUTH = [(b"authorization", f"Bearer {TOKEN}".encode()), (b"content-type", b"application/json")]
GREETINGS = [["hi", "my name is Alice", "yes", "bye"],
             ["hello", "I'm Bob", "no thanks", "goodbye"]]
DIALOGUES = {
    "Planet trivia (W3C report)": ["mars", "is it saturn?", "jupiter"],
    "Cake vendor (dissertation, Algorithm 5 and appendix C)": [
        "hi", "I'd like a cake", "no", "no", "sponge", "chocolate", "bye"],
}

Send = Callable[[str, bytes], Awaitable[tuple[int, bytes]]]
"""POST a body to a path (and query); the answer's status and body."""


def asgi_client(app: Any, method: str = "POST") -> Send:
    """Requests handed to the app as an HTTP server would, one at a time."""

    async def post(target: str, body: bytes) -> tuple[int, bytes]:
        path, _, query = target.partition("?")
        scope = {
            "type": "http", "asgi": {"version": "3.0"}, "http_version": "1.1",
            "method": method, "scheme": "http", "path": path, "raw_path": path.encode(),
            "query_string": query.encode(), "root_path": "",
            "headers": [*AUTH, (b"content-length", str(len(body)).encode())],
            "client": ("127.0.0.1", 50000), "server": ("127.0.0.1", 8000),
        }
        sent = False
        status = 0
        chunks: list[bytes] = []

        async def receive() -> dict[str, Any]:
            nonlocal sent
            if sent:
                await asyncio.sleep(3600)
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}

        async def send(message: dict[str, Any]) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
            elif message["type"] == "http.response.body":
                chunks.append(message.get("body", b""))

        await app(scope, receive, send)
        return status, b"".join(chunks)

    return post


async def channel(post: Send, turns: int, tag: int = 0) -> int:
    done = 0
    sender = 0
    while done < turns:
        sender += 1
        for text in GREETINGS[sender % 2]:
            body = {"sender": f"s{tag}-{sender}", "message": text}
            status, _ = await post("/webhooks/rest/webhook?policy=anchor-greeter",
                                   json.dumps(body).encode())
            assert status == 200, status
            done += 1
    return done


async def inputs(post: Send, turns: int, policies: dict[str, int]) -> int:
    done = 0
    while done < turns:
        for name, lines in DIALOGUES.items():
            status, body = await post("/api/sessions",
                                      json.dumps({"policy_id": policies[name]}).encode())
            assert status == 201, (status, body)
            sid = json.loads(body)["id"]
            done += 1
            for text in lines:
                status, body = await post(f"/api/sessions/{sid}/input",
                                          json.dumps({"text": text}).encode())
                assert status == 200, (status, body)
                done += 1
                if json.loads(body)["status"] == "ended":
                    break
    return done


async def long_sessions(post: Send, turns: int, sids: list[str]) -> int:
    for _ in range(max(1, turns // len(sids))):
        for sid in sids:
            status, body = await post(f"/api/sessions/{sid}/input", b'{"text": "hi"}')
            assert status == 200, (status, body)
    return max(1, turns // len(sids)) * len(sids)


async def measure(path: str, turns: int, repeat: int, db: str | None = None,
                  senders: int = 1) -> tuple[list[float], int]:
    """Each round's CPU ms per turn (the warm-up left out), and the turns of all rounds."""
    with tempfile.TemporaryDirectory(prefix="dmpl-turn-path-") as tmp:
        greeter = Path(tmp) / "greeter.json"
        greeter.write_text(json.dumps(GREETER))
        examples = ROOT / "dmpl_core" / "examples"
        settings = Settings(
            database_url=db or f"sqlite:///{tmp}/bench.db", api_token=TOKEN, print_token=False,
            load=[str(greeter), str(examples / "planet_trivia.json"),
                  str(examples / "cake_vendor.json")],
            # One client starts every session here: the per-client and per-policy limits
            # would refuse it (they are for visitors), and no turn should wait on them.
            inputs_per_second=1e9, input_burst=10**9, session_starts_per_minute=0,
            max_live_sessions_per_policy=0,
        )
        app = create_app(settings)
        async with app.router.lifespan_context(app):
            post = asgi_client(app)
            _, listed = await asgi_client(app, "GET")("/api/policies", b"")
            policies = {p["name"]: p["id"] for p in json.loads(listed)}
            sids = []
            if path == "long":
                for _ in range(20):
                    _, body = await post("/api/sessions", json.dumps(
                        {"policy_id": policies["anchor-greeter"]}).encode())
                    sids.append(json.loads(body)["id"])
            out = []
            done = 0
            for _ in range(repeat + 1):  # the first round warms up
                t = time.process_time()
                if path == "long":
                    n = await long_sessions(post, turns, sids)
                else:  # ``senders`` conversations at once, as a loaded server has them
                    share = max(1, turns // senders)
                    n = sum(await asyncio.gather(*(
                        channel(post, share, k) if path == "channel"
                        else inputs(post, share, policies) for k in range(senders))))
                out.append((time.process_time() - t) / n * 1000)
                done += n
            return out[1:], done


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--turns", type=int, default=4000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--paths", default="channel,input")
    ap.add_argument("--senders", type=int, default=1,
                    help="conversations sent at once on the channel and input paths (their "
                    "turns meet in the event loop's passes, and share its commits)")
    ap.add_argument("--db", help="a database URL (a new, empty PostgreSQL database, say) "
                    "instead of SQLite in a temporary directory")
    a = ap.parse_args()
    print(f"app CPU per turn, in process (no HTTP server), {a.turns} turns a round, "
          f"{a.repeat} rounds after a warm-up, {a.senders} sender(s) at once")
    for path in a.paths.split(","):
        rounds, done = asyncio.run(measure(path, a.turns, a.repeat, a.db, a.senders))
        print(f"{path:8s} median {statistics.median(rounds):.3f} min {min(rounds):.3f} ms/turn  "
              f"(rounds: {', '.join(f'{r:.3f}' for r in rounds)}; {done} turns in all)",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
