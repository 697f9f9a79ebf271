"""Cross-process barge-in and live streams on PostgreSQL: inputs and log appends are
announced with NOTIFY, one listener per process hears the other processes'.

A process that stores an input sends ``NOTIFY dmpl_input`` in the same transaction
(PostgreSQL delivers it at commit, so a notified input is visible to every process).
The payload is ``"<session id> <input id> <origin>"``; ``origin`` names the sending
process, whose own actor already knows of the input. A transaction that appends to a
session's log sends ``NOTIFY dmpl_log`` with ``"<session id> <last log id> <origin>"``
(``0``: the session was deleted), so streams elsewhere read what they have not seen.
A transaction that writes a policy sends ``NOTIFY dmpl_policy`` (``"policy 0 <origin>"``),
so the chat channel's in-memory policy lookups (``server.runtime.refs``) are dropped.
Notifications are a hint, never the record: one missed (the listener was reconnecting)
only costs that barge-in, or delays a stream until the next one (and the listener
catches every stream up when it reconnects), since ordering, recovery and the log rest
on the rows and their locks.
"""

from __future__ import annotations

import asyncio
import logging
import secrets
from collections.abc import Callable

from sqlalchemy import Connection
from sqlalchemy import text as text_sql
from sqlalchemy.orm import Session

CHANNEL = "dmpl_input"
LOG_CHANNEL = "dmpl_log"
POLICY_CHANNEL = "dmpl_policy"
ORIGIN = secrets.token_hex(8)
"""This process, as named in the payloads it sends."""

KEEPALIVE_S = 30.0
"""How long the listener waits for a notification before it checks its connection
(a connection lost without a word from the server would otherwise go unnoticed)."""

log = logging.getLogger("server.runtime")

OnInput = Callable[[str, int], None]
"""Called on the event loop with (session id, input id) of another process's input."""
OnLog = Callable[[str, int], None]
"""Called on the event loop with (session id, last log id) of another process's append."""

_NOTIFY = text_sql("SELECT pg_notify(:channel, :payload)")


def input_notice(session_id: str, input_id: int) -> str:
    """The payload saying that input ``input_id`` of the session was stored."""
    return f"{session_id} {input_id} {ORIGIN}"


def log_notice(session_id: str, last_event: int) -> str:
    """The payload saying that the session's log now ends at ``last_event``."""
    return f"{session_id} {last_event} {ORIGIN}"


def announce_log(s: Connection | Session, session_id: str, last_event: int) -> None:
    """Notify the other processes, at ``s``'s commit, that the session's log now ends
    at ``last_event`` (``0``: the session was deleted)."""
    s.execute(_NOTIFY, {"channel": LOG_CHANNEL, "payload": log_notice(session_id, last_event)})


def announce_policy(s: Connection | Session) -> None:
    """Notify the other processes, at ``s``'s commit, that a policy was written."""
    s.execute(_NOTIFY, {"channel": POLICY_CHANNEL, "payload": f"policy 0 {ORIGIN}"})


def parse(payload: str) -> tuple[str, int] | None:
    """``(session id, number)`` of another process's notice; ``None`` for our own or
    for a payload that is not ours to read."""
    parts = payload.split(" ")
    if len(parts) != 3 or parts[2] == ORIGIN or not parts[1].isdigit():
        return None
    return parts[0], int(parts[1])


class InputListener:
    """A task holding one connection that ``LISTEN``s on both channels (``dmpl_log``
    only when ``on_log`` is given), reconnecting (with back-off) when it is lost; it
    never raises into the server. ``on_listen`` runs each time listening (re)starts:
    what was announced while it was not listening is lost."""

    def __init__(self, conninfo: str, on_input: OnInput, *, on_log: OnLog | None = None,
                 on_policy: OnLog | None = None,
                 on_listen: Callable[[], None] | None = None, backoff_s: float = 0.5,
                 max_backoff_s: float = 10.0, keepalive_s: float = KEEPALIVE_S) -> None:
        self.conninfo = conninfo
        self.on_input = on_input
        self.on_log = on_log
        self.on_policy = on_policy
        self.on_listen = on_listen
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
        import psycopg  # here: a SQLite server never needs it (a quarter second to import)

        conn = await psycopg.AsyncConnection.connect(self.conninfo, autocommit=True)
        try:
            await conn.execute(f"LISTEN {CHANNEL}")
            if self.on_log is not None:
                await conn.execute(f"LISTEN {LOG_CHANNEL}")
            if self.on_policy is not None:
                await conn.execute(f"LISTEN {POLICY_CHANNEL}")
            self.connections += 1
            self.backend_pid = conn.info.backend_pid
            self.listening.set()
            if self.connections > 1:
                log.warning("input listener: reconnected")
            if self.on_listen is not None:
                self._call(self.on_listen)
            while True:
                async for note in conn.notifies(timeout=self.keepalive_s):
                    self._deliver(note.channel, note.payload)
                await conn.execute("SELECT 1")  # quiet for a while: is it still there?
        finally:
            self.listening.clear()
            await conn.close()

    def _deliver(self, channel: str, payload: str) -> None:
        parsed = parse(payload)
        if parsed is None:
            return
        handler = (self.on_log if channel == LOG_CHANNEL
                   else self.on_policy if channel == POLICY_CHANNEL else self.on_input)
        if handler is not None:
            self._call(handler, *parsed)

    @staticmethod
    def _call(fn: Callable[..., None], *args: object) -> None:
        try:
            fn(*args)
        except Exception:  # a bug in a callback must not stop the listening
            log.exception("listener: calling %r with %r failed", fn, args)
