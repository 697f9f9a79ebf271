"""This process's SQLite write lock, which a checkpoint can get ahead of the queue for."""

from __future__ import annotations

import threading
import time


class WriterLock:
    """One writer at a time, as ``threading.Lock``; and ``first`` for the checkpoint.

    ``threading.Lock`` is not fair: a writer that releases it and at once takes it again
    keeps a thread that waits for it out for as long as it goes on writing (the event
    loop's turns do exactly that under load). Every writer passes a turnstile before the
    lock; ``first`` holds the turnstile while it waits, so it gets the lock once the
    writers already past the turnstile are done."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._turnstile = threading.Lock()

    def acquire(self, timeout: float = -1) -> bool:
        if timeout < 0:
            with self._turnstile:
                pass
            return self._lock.acquire()
        deadline = time.monotonic() + timeout
        if not self._turnstile.acquire(timeout=timeout):
            return False
        self._turnstile.release()
        return self._lock.acquire(timeout=max(0.0, deadline - time.monotonic()))

    def first(self, timeout: float) -> bool:
        """Take the lock before any writer that has not reached it yet."""
        deadline = time.monotonic() + timeout
        if not self._turnstile.acquire(timeout=timeout):
            return False
        try:
            return self._lock.acquire(timeout=max(0.0, deadline - time.monotonic()))
        finally:
            self._turnstile.release()

    def release(self) -> None:
        self._lock.release()
