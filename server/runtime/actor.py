"""One live session: an asyncio task with an input queue, driving turns in slices."""

from __future__ import annotations

import asyncio
import logging
import threading
from typing import TYPE_CHECKING

from server.runtime._store import SessionGone, insert_input
from server.runtime._turn import Loaded, TurnResult, TurnWork

if TYPE_CHECKING:
    from server.runtime.manager import SessionManager

log = logging.getLogger("server.runtime")


class ActorClosed(Exception):
    """The session was deleted (or the server is stopping) before the input ran."""


class Actor:
    """Processes a session's inputs one at a time, in arrival order.

    ``new_input`` is the thread-safe flag the machine polls (``should_stop``): it is set
    when an input arrives while a turn runs, which stops that turn at the next
    statement boundary so the new input barges in (§5.5).
    """

    def __init__(self, manager: SessionManager, session_id: str, cache: Loaded | None) -> None:
        self.manager = manager
        self.session_id = session_id
        self.cache = cache
        self.queue: asyncio.Queue[int] = asyncio.Queue()
        self.waiters: dict[int, asyncio.Future[TurnResult]] = {}
        self.new_input = threading.Event()
        self.busy = False
        self.closed = False
        self._arrival = asyncio.Lock()
        self.task = asyncio.get_running_loop().create_task(self._run())

    # -- arrivals -------------------------------------------------------------
    async def submit(self, text: str | None, intent: str | None) -> TurnResult:
        if self.busy:
            self.new_input.set()  # stop the running turn now; the input is stored next
        loop = asyncio.get_running_loop()
        fut: asyncio.Future[TurnResult] = loop.create_future()
        async with self._arrival:
            if self.closed:
                raise ActorClosed(self.session_id)
            input_id = await self.manager.io(
                insert_input, self.manager.db, self.session_id, text, intent
            )
            self.waiters[input_id] = fut
            self.queue.put_nowait(input_id)
            if self.busy:
                self.new_input.set()
        return await fut

    def enqueue(self, input_id: int) -> None:
        """Process an input stored earlier (recovery): no one waits for its result."""
        self.queue.put_nowait(input_id)

    def _input_waiting(self) -> bool:
        return not self.queue.empty() or self._arrival.locked()

    # -- the loop -------------------------------------------------------------
    async def _run(self) -> None:
        idle = self.manager.settings.idle_unload_seconds
        try:
            while not self.closed:
                try:
                    target = await asyncio.wait_for(self.queue.get(), timeout=idle)
                except TimeoutError:
                    if not self._input_waiting() and not self.waiters:
                        break  # idle: unload (no await between this check and forget)
                    continue
                if target < 0:
                    continue  # wake-up sentinel
                await self._process(target)
        finally:
            self.manager.forget(self)
            for fut in self.waiters.values():
                if not fut.done():
                    fut.set_exception(ActorClosed(self.session_id))
            self.waiters.clear()

    async def _process(self, target: int) -> None:
        while not self.closed:
            work = TurnWork(self.manager.db, self.manager.programs, self.session_id, target,
                            self.cache, self.manager.recovering,
                            self.manager.settings.slice_ms)
            try:
                result = await self._one_turn(work)
            except SessionGone as exc:
                self.closed = True
                self._fail_all(exc)
                return
            except Exception as exc:
                log.exception("turn failed for session %s", self.session_id)
                self.cache = None
                fut = self.waiters.pop(target, None)
                if fut is not None and not fut.done():
                    fut.set_exception(exc)
                return
            self.cache = work.cache
            self.manager.recovering.discard(result.input_id)
            if result.entries:
                self.manager.bus.publish(self.session_id, result.entries)
            fut = self.waiters.pop(result.input_id, None)
            if fut is not None and not fut.done():
                fut.set_result(result)
            if result.input_id >= target:
                return

    async def _one_turn(self, work: TurnWork) -> TurnResult:
        call = self.manager.call
        self.busy = True
        self.new_input.clear()
        try:
            while True:
                result = await call(work.step, self.new_input.is_set)
                if result is not None:
                    return result
                if self._input_waiting() or self.closed:
                    return await call(work.commit, "interrupted")
                self.new_input.clear()  # only the slice ended: carry on in the next one
        except BaseException:
            await asyncio.shield(call(work.abort))
            raise
        finally:
            self.busy = False

    def _fail_all(self, exc: Exception) -> None:
        for fut in self.waiters.values():
            if not fut.done():
                fut.set_exception(exc)
        self.waiters.clear()

    def close(self) -> None:
        """Stop after the current turn; waiting inputs fail with ``ActorClosed``."""
        self.closed = True
        self.new_input.set()
        self.queue.put_nowait(-1)
