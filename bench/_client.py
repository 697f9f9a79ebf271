"""A light HTTP/1.1 client for the load benchmarks: standard library only.

One keep-alive connection, one request at a time, JSON in and out. httpx needed much of the
machine's second core to drive the servers, so the floor it measured was its own limit; this
client costs a fraction of that, and the same client drives the service and its floor.
Loopback only.
"""

from __future__ import annotations

import asyncio
import json
import urllib.parse
import urllib.request
from typing import Any

__all__ = ["Connection", "Response", "get_json"]

LOOPBACK = {"127.0.0.1", "localhost", "::1"}


class Response:
    __slots__ = ("body", "status_code")

    def __init__(self, status_code: int, body: bytes) -> None:
        self.status_code = status_code
        self.body = body

    def json(self) -> Any:
        return json.loads(self.body)


class Connection:
    """``await c.post(path, body)`` on one keep-alive connection to ``base_url``."""

    def __init__(self, base_url: str, headers: dict[str, str]) -> None:
        u = urllib.parse.urlsplit(base_url)
        if u.hostname not in LOOPBACK:
            raise SystemExit(f"refusing a non-loopback target {u.hostname!r}")
        self.host, self.port = u.hostname, u.port or 80
        self._extra = "".join(f"{k}: {v}\r\n" for k, v in headers.items())
        self._reader: asyncio.StreamReader | None = None
        self._writer: asyncio.StreamWriter | None = None

    async def post(self, path: str, body: Any) -> Response:
        """POST ``body`` as JSON; retried once on a connection the server closed."""
        payload = json.dumps(body).encode()
        try:
            return await self._request(path, payload)
        except (ConnectionError, asyncio.IncompleteReadError):
            await self.aclose()
            return await self._request(path, payload)

    async def _request(self, path: str, payload: bytes) -> Response:
        if self._writer is None:
            self._reader, self._writer = await asyncio.open_connection(self.host, self.port)
        reader, writer = self._reader, self._writer
        assert reader is not None
        writer.write((f"POST {path} HTTP/1.1\r\nHost: {self.host}:{self.port}\r\n"
                      f"Content-Type: application/json\r\nContent-Length: {len(payload)}\r\n"
                      f"{self._extra}\r\n").encode("latin-1") + payload)
        await writer.drain()
        line = await reader.readline()
        if not line:
            raise ConnectionError("closed before the status line")
        status = int(line.split(b" ", 2)[1])
        length, chunked, close = None, False, False
        while True:
            h = await reader.readline()
            if h in (b"\r\n", b"\n", b""):
                break
            k, _, v = h.partition(b":")
            k, v = k.strip().lower(), v.strip().lower()
            if k == b"content-length":
                length = int(v)
            elif k == b"transfer-encoding" and b"chunked" in v:
                chunked = True
            elif k == b"connection" and v == b"close":
                close = True
        if chunked:
            parts = []
            while True:
                size = int((await reader.readline()).split(b";")[0].strip(), 16)
                if size == 0:
                    while (await reader.readline()) not in (b"\r\n", b"\n", b""):
                        pass
                    break
                parts.append(await reader.readexactly(size))
                await reader.readline()
            data = b"".join(parts)
        elif length is not None:
            data = await reader.readexactly(length)
        else:
            data, close = await reader.read(), True
        if close:
            await self.aclose()
        return Response(status, data)

    async def aclose(self) -> None:
        if self._writer is not None:
            self._writer.close()
        self._reader = self._writer = None


def get_json(url: str, headers: dict[str, str] | None = None, timeout: float = 5) -> Any:
    """A blocking GET (setting up a benchmark, not measuring it)."""
    with urllib.request.urlopen(urllib.request.Request(url, headers=headers or {}),
                                timeout=timeout) as r:
        return json.loads(r.read())
