"""Cross-process barge-in on PostgreSQL: inputs are announced with NOTIFY, one
listener per process hears the other processes' inputs.

A process that stores an input sends ``NOTIFY dmpl_input`` in the same transaction
(PostgreSQL delivers it at commit, so a notified input is visible to every process).
The payload is ``"<session id> <input id> <origin>"``; ``origin`` names the sending
process, whose own actor already knows of the input. Notifications are a hint, never
the record: one missed (the listener was reconnecting) only costs that barge-in, since
ordering and recovery rest on the rows and their locks.
"""

from __future__ import annotations

import asyncio
import logging
import secrets
from collections.abc import Callable

import psycopg
from sqlalchemy import Connection
from sqlalchemy import text as text_sql

CHANNEL = "dmpl_input"
ORIGIN = secrets.token_hex(8)
"""This process, as named in the payloads it sends."""

KEEPALIVE_S = 30.0
"""How long the listener waits for a notification before it checks its connection
(a connection lost without a word from the server would otherwise go unnoticed)."""

log = logging.getLogger("server.runtime")

OnInput = Callable[[str, int], None]
"""Called on the event loop with (session id, input id) of another process's input."""


def announce_input(s: Connection, session_id: str, input_id: int) -> None:
    """Notify the other processes, at ``s``'s commit, that an input was stored."""
    s.execute(text_sql("SELECT pg_notify(:channel, :payload)"),
              {"channel": CHANNEL, "payload": f"{session_id} {input_id} {ORIGIN}"})


def parse(payload: str) -> tuple[str, int] | None:
    """``(session id, input id)`` of another process's input; ``None`` for our own or
    for a payload that is not ours to read."""
    parts = payload.split(" ")
    if len(parts) != 3 or parts[2] == ORIGIN or not parts[1].isdigit():
        return None
    return parts[0], int(parts[1])


class InputListener:
    """A task holding one ``LISTEN`` connection, reconnecting (with back-off) when it
    is lost; it never raises into the server."""

    def __init__(self, conninfo: str, on_input: OnInput, *, backoff_s: float = 0.5,
                 max_backoff_s: float = 10.0, keepalive_s: float = KEEPALIVE_S) -> None:
        self.conninfo = conninfo
        self.on_input = on_input
        self.backoff_s = backoff_s
        self.max_backoff_s = max_backoff_s
        self.keepalive_s = keepalive_s
        self.connections = 0  # how many times LISTEN took effect
        self.backend_pid: int | None = None  # of the current connection
        self.listening = asyncio.Event()  # set while a connection listens
        self._task: asyncio.Task[None] | None = None

    def start(self) -> None:
        self._task = asyncio.get_running_loop().create_task(self._run())

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            await asyncio.gather(self._task, return_exceptions=True)
            self._task = None

    async def _run(self) -> None:
        delay = self.backoff_s
        while True:
            connected = self.connections
            try:
                await self._listen()
            except Exception as exc:  # the connection is gone (or never came)
                if self.connections > connected:
                    delay = self.backoff_s  # it had worked: start the back-off afresh
                self.backend_pid = None
                log.warning("input listener: %s; reconnecting in %.1f s",
                            str(exc).strip() or type(exc).__name__, delay)
                await asyncio.sleep(delay)
                delay = min(delay * 2, self.max_backoff_s)

    async def _listen(self) -> None:
        conn = await psycopg.AsyncConnection.connect(self.conninfo, autocommit=True)
        try:
            await conn.execute(f"LISTEN {CHANNEL}")
            self.connections += 1
            self.backend_pid = conn.info.backend_pid
            self.listening.set()
            if self.connections > 1:
                log.warning("input listener: reconnected")
            while True:
                async for note in conn.notifies(timeout=self.keepalive_s):
                    self._deliver(note.payload)
                await conn.execute("SELECT 1")  # quiet for a while: is it still there?
        finally:
            self.listening.clear()
            await conn.close()

    def _deliver(self, payload: str) -> None:
        parsed = parse(payload)
        if parsed is None:
            return
        try:
            self.on_input(*parsed)
        except Exception:  # a bug in the callback must not stop the listening
            log.exception("input listener: handling %r failed", payload)
