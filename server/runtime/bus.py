"""In-process publish/subscribe of log entries, for the live stream."""

from __future__ import annotations

import asyncio
from collections import defaultdict
from typing import Any

Entry = dict[str, Any]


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
    def __init__(self) -> None:
        self._subs: dict[str, set[Subscription]] = defaultdict(set)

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

    def publish(self, session_id: str, entries: list[Entry]) -> None:
        for sub in list(self._subs.get(session_id, ())):
            for entry in entries:
                sub.put(entry)

    def end(self, session_id: str) -> None:
        """Tell every stream of the session that nothing more will come (it was deleted)."""
        for sub in list(self._subs.get(session_id, ())):
            sub.put(None)
