"""Request heads are capped (issue 12 item 8): a real ``dmpl serve`` on loopback answers 431 to
an oversized header without reading it all, keeps answering ``/healthz``, and still takes
ordinary requests (with large bodies) on the same kind of connection."""

from __future__ import annotations

import json
import socket
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from srv_helpers import AUTH
from srv_process import ServerProcess

LIMIT = 16_384


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    where = tmp_path_factory.mktemp("header-cap")
    proc = ServerProcess(f"sqlite:///{where / 'dmpl.db'}", where / "server.log").start()
    try:
        yield proc
    finally:
        proc.stop()


def _raw(port: int, head: bytes, then: bytes = b"", chunks: int = 0) -> tuple[bytes, int]:
    """Send ``head`` (then ``chunks`` × ``then``) and read the answer: (answer, bytes sent)."""
    sent = 0
    with socket.create_connection(("127.0.0.1", port), timeout=10) as sock:
        try:
            sock.sendall(head)
            sent += len(head)
            for _ in range(chunks):
                sock.sendall(then)
                sent += len(then)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the server closed the connection: what is wanted
        answer = b""
        try:
            while chunk := sock.recv(65536):
                answer += chunk
        except (ConnectionResetError, TimeoutError):
            pass
    return answer, sent


def test_an_oversized_header_is_431_and_not_read_in_full(server: ServerProcess) -> None:
    head = b"GET /api/policies HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer "
    chunk = b"a" * 65_536
    t0 = time.monotonic()
    answer, sent = _raw(server.port, head, chunk, chunks=1600)  # up to 100 MiB
    elapsed = time.monotonic() - t0
    assert answer.startswith(b"HTTP/1.1 431 "), answer[:200]
    body = json.loads(answer.split(b"\r\n\r\n", 1)[1])
    assert body["errors"][0]["code"] == "headers_too_large"
    assert sent < 50 * 2**20, f"the client got to send {sent} bytes"
    assert elapsed < 10
    assert httpx.get(server.url + "/healthz", timeout=5).status_code == 200


def test_many_headers_over_the_limit_are_431_too(server: ServerProcess) -> None:
    many = b"".join(b"X-Pad-%d: %s\r\n" % (i, b"b" * 100) for i in range(200))
    answer, _ = _raw(server.port, b"GET /healthz HTTP/1.1\r\nHost: x\r\n" + many + b"\r\n")
    assert answer.startswith(b"HTTP/1.1 431 "), answer[:200]


def test_heads_under_the_limit_and_large_bodies_pass(server: ServerProcess) -> None:
    pad = "p" * (LIMIT - 2_000)
    with httpx.Client(base_url=server.url, headers=AUTH, timeout=10) as client:
        r = client.get("/api/policies", headers={"X-Pad": pad})
        assert r.status_code == 200, r.text
        # A body much larger than the head limit, sent with its head in one write.
        big = {"document": {"dmpl": "1.0", "main": {"@act": "`hi`"}, "pad": "q" * 500_000}}
        r = client.post("/api/validate", json=big)
        assert r.status_code == 200 and r.json()["valid"] is False, r.text
        # The same keep-alive connection: the next request's head is counted afresh.
        for _ in range(3):
            assert client.get("/api/policies", headers={"X-Pad": pad}).status_code == 200
        r = client.get("/api/policies", headers={"X-Pad": pad * 2})
        assert r.status_code == 431


def test_the_limit_is_a_setting(tmp_path: Path) -> None:
    proc = ServerProcess(f"sqlite:///{tmp_path / 'dmpl.db'}", tmp_path / "server.log",
                         DMPL_MAX_HEADER_BYTES="4096").start()
    try:
        r = httpx.get(proc.url + "/healthz", headers={"X-Pad": "p" * 5000}, timeout=5)
        assert r.status_code == 431
        assert httpx.get(proc.url + "/healthz", headers={"X-Pad": "p" * 3000},
                         timeout=5).status_code == 200
    finally:
        proc.stop()
