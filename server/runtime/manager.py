"""The live sessions of this process and the thread pool their turns run on."""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

from server._core import ProgramCache
from server.db.engine import Database
from server.db.inline import CHECKPOINT_EVERY
from server.runtime import _store
from server.runtime._start import Started, StartWork
from server.runtime._turn import TurnResult
from server.runtime.actor import Actor
from server.runtime.bus import Entry, EventBus
from server.runtime.notify import InputListener
from server.runtime.refs import ChannelRefs
from server.settings import Settings

T = TypeVar("T")
log = logging.getLogger("server.runtime")


class SessionManager:
    def __init__(self, settings: Settings, db: Database, programs: ProgramCache) -> None:
        self.settings = settings
        self.db = db
        self.programs = programs
        self.bus = EventBus(self._read_log)
        self.actors: dict[str, Actor] = {}
        self.on_forget: Callable[[str], None] = lambda session_id: None
        self.refs = ChannelRefs()
        self.recovering: set[int] = set()
        # PostgreSQL turns wait for row locks and the network: never on the event loop.
        self.inline_turn_ms = 0.0 if db.postgres else settings.inline_turn_ms
        self.executor = ThreadPoolExecutor(
            max_workers=max(1, settings.turn_workers), thread_name_prefix="dmpl-turn"
        )
        self.io_executor = ThreadPoolExecutor(
            max_workers=max(1, settings.io_workers), thread_name_prefix="dmpl-io"
        )
        self.listener: InputListener | None = None
        self._checkpoint: asyncio.Task[Any] | None = None

    async def listen(self, wait_s: float = 5.0) -> None:
        """On PostgreSQL, hear the inputs other processes store (cross-process
        barge-in) and their log appends (live streams); waits up to ``wait_s`` for the first ``LISTEN`` (it retries on its own)."""
        if not self.db.postgres:
            return  # SQLite: one process
        url = self.db.engine.url.set(drivername="postgresql")
        self.listener = InputListener(url.render_as_string(hide_password=False),
                                      self._remote_input, on_log=self._remote_log,
                                      on_policy=self._remote_policy,
                                      on_listen=self._listening)
        self.listener.start()
        try:
            async with asyncio.timeout(wait_s):
                await self.listener.listening.wait()
        except TimeoutError:
            log.warning("input listener not connected yet; barge-in from other processes "
                        "waits for it")

    def _listening(self) -> None:
        """(Re)started listening: what was announced meanwhile is lost."""
        self.bus.catch_up_all()
        self.refs.forget_policies()

    def _remote_policy(self, _what: str, _number: int) -> None:
        self.refs.forget_policies()

    def _remote_input(self, session_id: str, input_id: int) -> None:
        actor = self.actors.get(session_id)
        if actor is not None:
            actor.remote_input(input_id)

    def _remote_log(self, session_id: str, last_event: int) -> None:
        if last_event == 0:  # deleted over there: the read finds it gone, streams end
            self.bus.catch_up(session_id)
        else:
            self.bus.announced(session_id, last_event)

    async def _read_log(self, session_id: str, after: int) -> list[Entry] | None:
        return await self.io(_store.entries_after, self.db, session_id, after)

    async def call(self, fn: Callable[..., T], *args: Any) -> T:
        """Run a turn's blocking step on the turn pool."""
        loop = asyncio.get_running_loop()
        return await loop.run_in_executor(self.executor, fn, *args)

    async def io(self, fn: Callable[..., T], *args: Any) -> T:
        """Run short blocking database work on its own small pool (not behind turns).

        Few threads on purpose: every runnable thread competes for the GIL with the
        event loop, and a crowd of them makes the loop wait.
        """
        loop = asyncio.get_running_loop()
        return await loop.run_in_executor(self.io_executor, fn, *args)

    async def read(self, fn: Callable[..., T], *args: Any) -> T:
        """``fn(connection, *args)``: a short indexed read. On SQLite it runs on the event
        loop's own connection (a thread hop costs more than the read); elsewhere on a
        pooled connection in the I/O pool."""
        inline = self.db.inline() if self.inline_turn_ms > 0 else None
        if inline is not None:
            return fn(inline, *args)
        return await self.io(self._read_pooled, fn, *args)

    def _read_pooled(self, fn: Callable[..., T], *args: Any) -> T:
        with self.db.read_conn() as c:
            try:
                return fn(c, *args)
            finally:
                c.rollback()

    def actor(self, session_id: str) -> Actor:
        actor = self.actors.get(session_id)
        if actor is None or actor.closed:
            actor = Actor(self, session_id, None)
            self.actors[session_id] = actor
        return actor

    def forget(self, actor: Actor) -> None:
        if self.actors.get(actor.session_id) is actor:
            del self.actors[actor.session_id]
            self.on_forget(actor.session_id)

    @property
    def live(self) -> int:
        return len(self.actors)

    async def start(
        self, policy_id: int | None, version: int | None, seed: int | None, *,
        ack_mode: bool = False, sender: str | None = None, draft: Any = None,
    ) -> Started:
        work = StartWork(self.db, self.programs, policy_id, version, seed, ack_mode, sender,
                         draft, self.settings.max_state_bytes)
        started = self._start_inline(work)
        if started is None:
            started = await self.call(work.finish)
        sid = started.row["id"]
        self.actors[sid] = Actor(self, sid, started.loaded)
        return started

    def _start_inline(self, work: StartWork) -> Started | None:
        """The start on the event loop when it is short: a stored version whose program
        is compiled, a start turn within the budget, the write lock free at once."""
        if self.inline_turn_ms <= 0 or work.policy_id is None:
            return None  # (a draft is hashed and maybe compiled: not on the loop)
        inline = self.db.inline()
        if inline is None or not (work.prepare(inline) and work.run(self.inline_turn_ms)):
            return None
        writer = inline.writer()
        if writer is None:
            return None
        started = work.store(writer)
        self.committed_inline()
        return started

    def committed_inline(self) -> None:
        """After a commit on the event loop's connection: every ``CHECKPOINT_EVERY``
        of them, checkpoint the log in the pool (that connection never does)."""
        inline = self.db.inline()
        if inline is None or inline.commits < CHECKPOINT_EVERY:
            return
        if self._checkpoint is None or self._checkpoint.done():
            inline.commits = 0
            self._checkpoint = asyncio.create_task(self._checkpoint_log())

    async def _checkpoint_log(self) -> None:
        try:
            await self.io(self.db.checkpoint)
        except Exception:  # the next one may succeed; SQLite's log is intact meanwhile
            log.exception("checkpointing the SQLite log failed")

    async def submit(self, session_id: str, text: str | None, intent: str | None) -> TurnResult:
        return await self.actor(session_id).submit(text, intent)

    async def ack(self, session_id: str, seq: int) -> int:
        entry, acked = await self.io(_store.acknowledge, self.db, session_id, seq)
        if entry is not None:
            self.bus.publish(session_id, [entry])
        return acked

    async def delete(self, session_id: str) -> bool:
        actor = self.actors.get(session_id)
        if actor is not None:
            actor.close()
        gone = await self.io(_store.delete_session, self.db, session_id)
        self.bus.end(session_id)
        return gone

    async def recover(self) -> int:
        """Queue every input that was stored but never processed (e.g. after SIGKILL)."""
        pending = await self.io(_store.pending_sessions, self.db)
        for sid, ids in pending.items():
            self.recovering.update(ids)
            self.actor(sid).enqueue(ids[-1])
        if pending:
            log.info("recovering %d input(s) in %d session(s)",
                     sum(map(len, pending.values())), len(pending))
        return sum(map(len, pending.values()))

    async def shutdown(self, timeout: float = 10.0) -> None:
        if self.listener is not None:
            await self.listener.stop()
        actors = list(self.actors.values())
        for actor in actors:
            actor.close()
        if actors:
            await asyncio.wait([a.task for a in actors], timeout=timeout)
        if self._checkpoint is not None:
            await asyncio.wait([self._checkpoint], timeout=timeout)
        self.executor.shutdown(wait=False, cancel_futures=True)
        self.io_executor.shutdown(wait=False, cancel_futures=True)
