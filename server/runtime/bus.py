"""In-process publish/subscribe of log entries, for the live stream.

A session's log ids are dense (1, 2, 3, …), so the bus can tell when it is missing
entries: for every session with subscribers it keeps the last id it has handed them
(``published``), hands over only the entries that follow it, and when entries arrive
past a hole (another process's turn, not read yet; or two local commits published out
of order) it reads the log after ``published`` once (``fetch``) and hands over what it
finds, in order. Sessions without subscribers cost one dict look-up per publish.
"""

from __future__ import annotations

import asyncio
import logging
from collections import defaultdict
from collections.abc import Awaitable, Callable
from typing import Any

Entry = dict[str, Any]
Fetch = Callable[[str, int], Awaitable[list[Entry] | None]]
"""``(session id, after)`` → the log entries after ``after`` in id order, or ``None``
when the session is gone."""

log = logging.getLogger("server.runtime")


class Subscription:
    """A bounded queue of entries for one stream; a slow reader loses the oldest."""

    def __init__(self, bus: EventBus, session_id: str, size: int = 1000) -> None:
        self.bus = bus
        self.session_id = session_id
        self.queue: asyncio.Queue[Entry | None] = asyncio.Queue(size)
        self.overflowed = False

    def put(self, entry: Entry | None) -> None:
        if self.queue.full():
            self.overflowed = True
            self.queue.get_nowait()
        self.queue.put_nowait(entry)

    def close(self) -> None:
        self.bus.unsubscribe(self)


class EventBus:
    def __init__(self, fetch: Fetch | None = None) -> None:
        self._subs: dict[str, set[Subscription]] = defaultdict(set)
        self._fetch = fetch
        self._published: dict[str, int] = {}  # only for sessions with subscribers
        self._fetching: dict[str, asyncio.Task[None]] = {}
        self._again: set[str] = set()  # asked to catch up while a catch-up ran

    def subscribe(self, session_id: str) -> Subscription:
        sub = Subscription(self, session_id)
        self._subs[session_id].add(sub)
        return sub

    def unsubscribe(self, sub: Subscription) -> None:
        subs = self._subs.get(sub.session_id)
        if subs is not None:
            subs.discard(sub)
            if not subs:
                del self._subs[sub.session_id]
                self._published.pop(sub.session_id, None)

    def seen(self, session_id: str, last: int) -> None:
        """A new stream has read the log up to ``last``: the starting point when the
        session has none yet (the first subscriber's)."""
        if session_id in self._subs:
            self._published.setdefault(session_id, last)

    def publish(self, session_id: str, entries: list[Entry]) -> None:
        """Hand committed entries (in id order) to the session's streams."""
        subs = self._subs.get(session_id)
        if not subs or not entries:
            return
        last = self._published.get(session_id)
        if last is not None:
            if entries[0]["id"] > last + 1:  # a hole before these: read it all
                self.catch_up(session_id)
                return
            entries = [e for e in entries if e["id"] > last]
            if not entries:
                return
        self._published[session_id] = entries[-1]["id"]
        for sub in list(subs):
            for entry in entries:
                sub.put(entry)

    def announced(self, session_id: str, last: int) -> None:
        """Another process committed the session's log up to ``last``."""
        if session_id in self._subs and last > self._published.get(session_id, -1):
            self.catch_up(session_id)

    def catch_up_all(self) -> None:
        """Read every subscribed session's log once (announcements may have been lost)."""
        for session_id in list(self._subs):
            self.catch_up(session_id)

    def catch_up(self, session_id: str) -> None:
        """Read the log after ``published`` and publish it (one read at a time per
        session; a request during a read makes it read once more)."""
        if self._fetch is None or session_id not in self._subs:
            return
        if session_id in self._fetching:
            self._again.add(session_id)
            return
        task = asyncio.get_running_loop().create_task(self._catch_up(session_id))
        self._fetching[session_id] = task

    async def _catch_up(self, session_id: str) -> None:
        assert self._fetch is not None
        try:
            while session_id in self._subs:
                self._again.discard(session_id)
                after = self._published.get(session_id, 0)
                try:
                    entries = await self._fetch(session_id, after)
                except Exception:  # a database hiccup: the next announcement retries
                    log.exception("stream catch-up for session %s failed", session_id)
                    return
                if entries is None:
                    self.end(session_id)
                    return
                self.publish(session_id, entries)
                if session_id not in self._again:
                    return
        finally:
            self._fetching.pop(session_id, None)

    def end(self, session_id: str) -> None:
        """Tell every stream of the session that nothing more will come (it was deleted)."""
        for sub in list(self._subs.get(session_id, ())):
            sub.put(None)
