"""An actor's input queue and barge-in flag, small: a server keeps one actor per live
session (thousands), and ``asyncio.Queue`` (four deques, an event) and ``threading.Event``
(a condition with its own deque) were about 4.5 KiB of each actor's 11 (tracemalloc)."""

from __future__ import annotations

import asyncio
from typing import Generic, TypeVar

T = TypeVar("T")


class Inbox(Generic[T]):
    """First in, first out, for one consumer (the actor's task); ``put_nowait`` from the
    event loop's thread only."""

    __slots__ = ("_items", "_waiter")

    def __init__(self) -> None:
        self._items: list[T] = []
        self._waiter: asyncio.Future[None] | None = None

    def put_nowait(self, item: T) -> None:
        self._items.append(item)
        waiter = self._waiter
        if waiter is not None and not waiter.done():
            waiter.set_result(None)

    def empty(self) -> bool:
        return not self._items

    def get_nowait(self) -> T:
        return self._items.pop(0)

    async def get(self) -> T:
        while not self._items:
            self._waiter = asyncio.get_running_loop().create_future()
            try:
                await self._waiter
            finally:  # (cancelled by a timeout: an item put meanwhile stays for the next get)
                self._waiter = None
        return self._items.pop(0)


class Flag:
    """``threading.Event``'s ``set`` / ``clear`` / ``is_set`` without its condition: nothing
    waits on it, the turn's thread only polls it (a bool is read atomically)."""

    __slots__ = ("_set",)

    def __init__(self) -> None:
        self._set = False

    def set(self) -> None:
        self._set = True

    def clear(self) -> None:
        self._set = False

    def is_set(self) -> bool:
        return self._set
