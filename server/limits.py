"""Request size limit (413), per-session input and per-client action rate limits (429), and
the cap on live sessions per policy (429)."""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from typing import Any, Protocol

from starlette.types import ASGIApp, Message, Receive, Scope, Send


def _payload(limit: int) -> bytes:
    msg = f"request body exceeds the limit of {limit} bytes"
    return json.dumps({"errors": [{"pointer": "", "message": msg, "code": "too_large"}]}).encode()


def upload_limit(max_transcript_bytes: int) -> int:
    """The body limit of a multipart transcript upload: its files' bytes (which the route
    checks exactly) and room for the framing of many small files."""
    return 2 * max_transcript_bytes + 65_536


class BodyLimit:
    """ASGI middleware: answer 413 for a body over ``limit`` bytes (declared or streamed).

    ``uploads`` maps a path to the larger limit of its ``multipart/form-data`` POSTs (the
    transcript upload, which Starlette spools to disk): such a body is counted as it streams
    by, never buffered here."""

    def __init__(self, app: ASGIApp, limit: int, uploads: Mapping[str, int] | None = None
                 ) -> None:
        self.app = app
        self.limit = limit
        self.uploads = dict(uploads or {})

    def _upload_limit(self, scope: Scope) -> int | None:
        if scope.get("method") != "POST" or scope.get("path") not in self.uploads:
            return None
        for name, value in scope.get("headers", []):
            if name == b"content-type" and value.lower().startswith(b"multipart/form-data"):
                return max(self.limit, self.uploads[scope["path"]])
        return None

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        upload = self._upload_limit(scope)
        limit = self.limit if upload is None else upload
        for name, value in scope.get("headers", []):
            if name == b"content-length" and value.isdigit():
                if int(value) > limit:
                    await self._reject(send, limit)
                    return
                # The HTTP server reads exactly the declared length: nothing to count
                # (and no copy of every chat message's body to make).
                await self.app(scope, receive, send)
                return
        if upload is not None:
            await self._counted(scope, receive, send, upload)
            return
        # Read the whole body first (it is bounded by the limit), then replay it: an
        # error raised while the app reads would be reported as a parse error instead.
        chunks: list[bytes] = []
        seen = 0
        more = True
        while more:
            message = await receive()
            if message["type"] != "http.request":
                return  # the client went away
            chunk = message.get("body", b"")
            seen += len(chunk)
            if seen > self.limit:
                await self._reject(send, self.limit)
                return
            chunks.append(chunk)
            more = message.get("more_body", False)
        await self.app(scope, replayed(b"".join(chunks), receive), send)

    async def _counted(self, scope: Scope, receive: Receive, send: Send, limit: int) -> None:
        """Pass a streamed upload on, counting: past ``limit`` the app sees the client leave
        (and stops reading), its answer is dropped, and the client gets the 413."""
        seen = 0
        over = False
        started = False

        async def counting() -> Message:
            nonlocal seen, over
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > limit:
                    over = True
                    return {"type": "http.disconnect"}
            return message

        async def guarded(message: Message) -> None:
            nonlocal started
            if over and not started:
                return
            started = True
            await send(message)

        try:
            await self.app(scope, counting, guarded)
        except Exception:
            if not over or started:
                raise
        if over and not started:
            await self._reject(send, limit)

    async def _reject(self, send: Send, limit: int) -> None:
        body = _payload(limit)
        headers: list[Any] = [
            (b"content-type", b"application/json"),
            (b"content-length", str(len(body)).encode()),
        ]
        await send({"type": "http.response.start", "status": 413, "headers": headers})
        await send({"type": "http.response.body", "body": body})


def replayed(body: bytes, receive: Receive) -> Receive:
    """``receive`` giving a body already read once more, then what the client sends next."""
    given = False

    async def again() -> Message:
        nonlocal given
        if not given:
            given = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return again


class RateLimiter:
    """Token buckets keyed by session id: ``rate`` inputs per second, ``burst`` at once."""

    def __init__(self, rate: float, burst: int) -> None:
        self.rate = rate
        self.burst = float(max(burst, 1))
        self._buckets: dict[str, tuple[float, float]] = {}

    def take(self, key: str) -> float | None:
        """Spend one token; on refusal, the seconds to wait before the next is due."""
        now = time.monotonic()
        tokens, stamp = self._buckets.get(key, (self.burst, now))
        tokens = min(self.burst, tokens + (now - stamp) * self.rate)
        if tokens >= 1.0:
            self._buckets[key] = (tokens - 1.0, now)
            if len(self._buckets) > 100_000:
                self._prune(now)
            return None
        self._buckets[key] = (tokens, now)
        return (1.0 - tokens) / self.rate if self.rate > 0 else 60.0

    def _prune(self, now: float) -> None:
        full = [k for k, (t, s) in self._buckets.items() if t + (now - s) * self.rate >= self.burst]
        for k in full:
            del self._buckets[k]


ACTIONS = ("session_starts", "uploads", "policy_writes", "jobs")
"""What a client is limited in (``DMPL_<ACTION>_PER_MINUTE`` and ``DMPL_<ACTION>_BURST``)."""


class ClientLimits:
    """One token bucket per client address and action (``ACTIONS``): a flood of session
    starts, uploads, policy writes or synthesis jobs from one client is refused with the
    seconds until its next one is due, while everyone else carries on. A rate of 0 turns
    the action's limit off. In memory and per process, like the input limit."""

    def __init__(self, per_minute: Mapping[str, float], burst: Mapping[str, int]) -> None:
        self._buckets = {action: RateLimiter(per_minute[action] / 60.0, burst[action])
                         for action in ACTIONS if per_minute[action] > 0}

    def take(self, action: str, client: str) -> float | None:
        """Spend one of ``client``'s ``action``; on refusal, the seconds to wait."""
        bucket = self._buckets.get(action)
        return None if bucket is None else bucket.take(client)


class Unloadable(Protocol):
    def unload(self) -> bool: ...


class LiveCap:
    """At most ``cap`` live sessions (loaded in this process) per policy.

    The runtime's ``actors`` are the live sessions; this keeps the ones the API started,
    per policy in start order, and the runtime tells it (``forget``) when one leaves
    memory. At the cap, a start first unloads the policy's oldest idle session, as the
    idle time would later (it is durable: its next input loads it again), so the cap
    bounds memory, not visitors; only when every one of them is mid-turn is the start
    refused. A start costs a few dictionary operations whatever the number of live
    sessions (it scanned them all before: 6% of a channel turn's CPU at the cap).
    0 turns the cap off."""

    def __init__(self, cap: int) -> None:
        self.cap = cap
        self._policy_of: dict[str, int] = {}
        self._started: dict[int, dict[str, None]] = {}  # per policy, in start order

    def make_room(self, actors: Mapping[str, Unloadable], policy_id: int) -> bool:
        """Room for one more live session of ``policy_id``; ``False``: none can be made."""
        if self.cap <= 0 or len(actors) < self.cap:
            return True
        mine = self._started.get(policy_id, {})
        if len(mine) < self.cap:
            return True
        stale: list[str] = []
        unloaded: str | None = None
        for sid in mine:
            actor = actors.get(sid)
            if actor is None:  # (the runtime forgets every session it unloads: defensive)
                stale.append(sid)
            elif actor.unload():
                unloaded = sid
                break  # the unload forgot ``sid``: ``mine`` changed under the loop
        for sid in stale:
            self.forget(sid)
        if unloaded is not None:
            self.forget(unloaded)  # (already done when the runtime's hook is wired)
            return True
        return len(self._started.get(policy_id, {})) < self.cap

    def started(self, session_id: str, policy_id: int | None) -> None:
        if self.cap > 0 and policy_id is not None:
            self._policy_of[session_id] = policy_id
            self._started.setdefault(policy_id, {})[session_id] = None

    def forget(self, session_id: str) -> None:
        """``session_id`` left memory (unloaded, ended or deleted)."""
        policy_id = self._policy_of.pop(session_id, None)
        if policy_id is not None:
            mine = self._started[policy_id]
            del mine[session_id]
            if not mine:
                del self._started[policy_id]
