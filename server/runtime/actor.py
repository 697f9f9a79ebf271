"""One live session: an asyncio task with an input queue, driving turns in slices."""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import TYPE_CHECKING

from server.runtime._inbox import Flag, Inbox
from server.runtime._store import SessionEnded, SessionGone, insert_input
from server.runtime._turn import Fresh, Loaded, TurnResult, TurnWork

if TYPE_CHECKING:
    from server.runtime.manager import SessionManager

log = logging.getLogger("server.runtime")


class ActorClosed(Exception):
    """The session was deleted (or the server is stopping) before the input ran."""


@dataclass
class Arrival:
    """An input handed to the actor before it was stored (the session was idle).

    ``stored`` resolves once the input has its id (or fails: nothing was stored);
    until then its submitter holds the arrival lock, so ids follow arrival order.
    """

    fresh: Fresh
    result: asyncio.Future[TurnResult]
    stored: asyncio.Future[int]
    work: TurnWork | None = None  # begun on the event loop already (``Actor._direct``)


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
        self.queue: Inbox[int | Arrival] = Inbox()
        self.waiters: dict[int, asyncio.Future[TurnResult]] = {}
        self.new_input = Flag()
        self.busy = False
        self.closed = False
        self._arrival = asyncio.Lock()
        self._arriving = 0  # submitters whose input is not yet stored (or handed over)
        self._running: TurnWork | None = None  # the turn in progress
        self._remote = False  # another process stored a newer input during this turn
        self.task = asyncio.get_running_loop().create_task(self._run())

    # -- arrivals -------------------------------------------------------------
    async def submit(self, text: str | None, intent: str | None) -> TurnResult:
        received = datetime.now(UTC)
        if self.busy:
            self.new_input.set()  # stop the running turn now; the input is stored next
        loop = asyncio.get_running_loop()
        fut: asyncio.Future[TurnResult] = loop.create_future()
        self._arriving += 1
        counted = True
        try:
            async with self._arrival:
                if self.closed:
                    raise ActorClosed(self.session_id)
                if not self.busy and self.queue.empty() and not self.waiters:
                    # Idle: the input is stored with its turn, in one transaction.
                    self._arriving -= 1  # handed over: from now on it is the turn
                    counted = False
                    fresh = Fresh(text, intent, received)
                    work = self._direct(fresh)
                    if isinstance(work, TurnResult):
                        return work
                    item = Arrival(fresh, fut, loop.create_future(), work)
                    self.queue.put_nowait(item)
                    await item.stored
                else:
                    input_id = await self.manager.io(
                        insert_input, self.manager.db, self.session_id, text, intent
                    )
                    self.waiters[input_id] = fut
                    self.queue.put_nowait(input_id)
                    self._arriving -= 1
                    counted = False
                    if self.busy:
                        self.new_input.set()
        finally:
            if counted:
                self._arriving -= 1
        return await fut

    def _direct(self, fresh: Fresh) -> TurnResult | TurnWork | None:
        """An idle session's turn run right here, on the event loop, when it is short: no
        hand-over to the actor's task and back (two task switches, about a tenth of a
        turn). Otherwise the work as far as it got (or ``None``: not begun), which the
        actor carries on in the pool. Nothing can interleave: this does not await."""
        if self.manager.inline_turn_ms <= 0:
            return None
        work = self._work(0)
        work.arrival = fresh
        try:
            result = self._inline(work)
        except BaseException as exc:
            self.cache = work.cache  # (nothing was stored)
            if isinstance(exc, Exception) and not isinstance(exc, SessionGone | SessionEnded):
                log.exception("turn failed for session %s", self.session_id)
            raise
        if result is None:
            return work
        self._finish(work, result)
        return result

    def remote_input(self, input_id: int) -> None:
        """Another process stored input ``input_id`` (PostgreSQL): a running turn for
        an older input stops at the next boundary, commits ``interrupted`` and releases
        the row lock, so that input runs next over there, as a local arrival would."""
        work = self._running
        # (0: the turn's input has no id yet, so it may be the newer one)
        if self.busy and work is not None and 0 < work.input_id < input_id:
            self._remote = True
            self.new_input.set()

    def enqueue(self, input_id: int) -> None:
        """Process an input stored earlier (recovery): no one waits for its result."""
        self.queue.put_nowait(input_id)

    def _input_waiting(self) -> bool:
        return not self.queue.empty() or self._arriving > 0

    # -- the loop -------------------------------------------------------------
    async def _run(self) -> None:
        idle = self.manager.settings.idle_unload_seconds
        try:
            while not self.closed:
                try:
                    # (``asyncio.timeout``, not ``wait_for``: no extra task per input)
                    async with asyncio.timeout(idle):
                        target = await self.queue.get()
                except TimeoutError:
                    if not self._input_waiting() and not self.waiters:
                        break  # idle: unload (no await between this check and forget)
                    continue
                if isinstance(target, Arrival):
                    await self._process_arrival(target)
                elif target >= 0:  # (negative: a wake-up sentinel)
                    await self._process(target)
        finally:
            self.manager.forget(self)
            for fut in self.waiters.values():
                if not fut.done():
                    fut.set_exception(ActorClosed(self.session_id))
            self.waiters.clear()
            while not self.queue.empty():
                left = self.queue.get_nowait()
                if isinstance(left, Arrival) and not left.stored.done():
                    left.stored.set_exception(ActorClosed(self.session_id))

    async def _process_arrival(self, item: Arrival) -> None:
        """Run an input that is stored with its turn (or first, when it has to be)."""
        if self.closed:
            item.stored.set_exception(ActorClosed(self.session_id))
            return
        begun = item.work is not None
        work = item.work or self._work(0)
        work.arrival = item.fresh

        def on_stored() -> None:
            if work.stored and not item.stored.done():
                self.waiters[work.target] = item.result
                item.stored.set_result(work.target)

        try:
            result = None if begun else self._inline(work)
            if result is None:
                result = await self._one_turn(work, on_stored)
            else:
                on_stored()
        except BaseException as exc:
            if not item.stored.done():  # nothing was stored: the submitter gets the error
                self.cache = work.cache
                if not isinstance(exc, Exception):
                    item.stored.cancel()
                    raise
                if not isinstance(exc, SessionGone | SessionEnded):  # expected: 404, 409
                    log.exception("turn failed for session %s", self.session_id)
                item.stored.set_exception(exc)
                return
            self._failed(work.target, exc)
            if not isinstance(exc, Exception):
                raise
            return
        self._finish(work, result)
        if result.input_id < work.target:  # older inputs were pending: run up to this one
            await self._process(work.target)

    def _inline(self, work: TurnWork) -> TurnResult | None:
        """The turn run on the event loop when it is short and nothing has to wait
        (SQLite only); ``None`` when it goes on in the pool."""
        budget = self.manager.inline_turn_ms
        if budget <= 0:
            return None
        try:
            result = work.try_inline(budget)
        except BaseException:
            work.abort()
            raise
        if result is not None:
            self.manager.committed_inline()
        return result

    def _work(self, target: int) -> TurnWork:
        return TurnWork(self.manager.db, self.manager.programs, self.session_id, target,
                        self.cache, self.manager.recovering, self.manager.settings.slice_ms,
                        max_state_bytes=self.manager.settings.max_state_bytes)

    def _failed(self, target: int, exc: BaseException) -> None:
        if isinstance(exc, SessionGone):
            self.closed = True
            self._fail_all(exc)
            return
        log.exception("turn failed for session %s", self.session_id, exc_info=exc)
        self.cache = None
        fut = self.waiters.pop(target, None)
        if fut is not None and not fut.done():
            fut.set_exception(exc)

    def _finish(self, work: TurnWork, result: TurnResult) -> None:
        self.cache = work.cache
        self.manager.recovering.discard(result.input_id)
        if result.entries:
            self.manager.bus.publish(self.session_id, result.entries)
        fut = self.waiters.pop(result.input_id, None)
        if fut is not None and not fut.done():
            fut.set_result(result)

    async def _process(self, target: int) -> None:
        while not self.closed:
            work = self._work(target)
            try:
                result = await self._one_turn(work)
            except Exception as exc:
                self._failed(target, exc)
                return
            self._finish(work, result)
            if result.input_id >= target:
                return

    async def _one_turn(self, work: TurnWork,
                        after_hop: Callable[[], None] | None = None) -> TurnResult:
        call = self.manager.call
        self.busy = True
        self._running, self._remote = work, False
        self.new_input.clear()
        try:
            while True:
                result = await call(work.step, self.new_input.is_set)
                if after_hop is not None:
                    after_hop()
                if result is not None:
                    return result
                if self._input_waiting() or self._remote or self.closed:
                    return await call(work.commit, "interrupted")
                self.new_input.clear()  # only the slice ended: carry on in the next one
        except BaseException:
            await asyncio.shield(call(work.abort))
            raise
        finally:
            if after_hop is not None:
                after_hop()
            self.busy = False
            self._running = None

    def _fail_all(self, exc: Exception) -> None:
        for fut in self.waiters.values():
            if not fut.done():
                fut.set_exception(exc)
        self.waiters.clear()

    def unload(self) -> bool:
        """Leave memory now if nothing is running, queued or arriving (as after the idle
        time): the session is durable, and its next input loads it again. ``False``: busy."""
        if self.closed or self.busy or self._input_waiting() or self.waiters:
            return False
        self.closed = True  # (no await since the check: no input can slip in between)
        self.manager.forget(self)
        self.queue.put_nowait(-1)
        return True

    def close(self) -> None:
        """Stop after the current turn; waiting inputs fail with ``ActorClosed``."""
        self.closed = True
        self.new_input.set()
        self.queue.put_nowait(-1)
