"""What the chat channel looks up on every message, kept in memory.

Each channel message names its policy (``?policy=`` id or name) and its sender; resolving
both through the database was about 40% of a greeter turn's server time (py-spy). Both
answers rarely change, so they are kept here:

- **Policies** (ref → id and ``public``): dropped whole whenever a policy is written in
  this process (after its commit) and, on PostgreSQL, when another process announces
  one (``NOTIFY dmpl_policy``, ``server.runtime.notify``) or the listener reconnects
  (what was announced meanwhile is lost). A miss that raced with a write is not kept
  (``generation``). Unknown refs are not kept: another process may create the policy.
- **Senders** (policy id, sender → session id): only a hint. A turn for the cached
  session reads the session's row anyway; when that says the session ended or is gone,
  the channel forgets the hint and resolves the sender in the database, as on a miss.
  So an entry needs no invalidation to stay correct; it is dropped when a turn ends the
  session, to save that detour.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

__all__ = ["ChannelRefs", "PolicyRef"]

PolicyRef = tuple[int, bool]
"""``(policy id, public)``."""

SENDERS = 100_000
"""Sender → session hints kept (least recently used dropped first)."""


class ChannelRefs:
    """In-process answers to the channel's two per-message lookups (see the module)."""

    def __init__(self, senders: int = SENDERS) -> None:
        self._policies: dict[str, PolicyRef] = {}
        self._senders: OrderedDict[tuple[int, str], str] = OrderedDict()
        self._max_senders = senders
        self._lock = threading.Lock()  # policy writes run in worker threads
        self.generation = 0
        """Bumped by every ``forget_policies``: a lookup that began before it is stale."""

    # -- policies ---------------------------------------------------------------------
    def policy(self, ref: str) -> PolicyRef | None:
        return self._policies.get(ref)

    def keep_policy(self, ref: str, found: PolicyRef, generation: int) -> None:
        """Keep ``found`` for ``ref`` unless a policy was written since ``generation``
        (read before the lookup)."""
        with self._lock:
            if generation == self.generation:
                self._policies[ref] = found

    def forget_policies(self) -> None:
        """A policy was created, renamed, made (non-)public or given a version."""
        with self._lock:
            self.generation += 1
            self._policies.clear()

    # -- senders ----------------------------------------------------------------------
    def session(self, policy_id: int, sender: str) -> str | None:
        key = (policy_id, sender)
        sid = self._senders.get(key)
        if sid is not None:
            self._senders.move_to_end(key)
        return sid

    def keep_session(self, policy_id: int, sender: str, session_id: str) -> None:
        self._senders[(policy_id, sender)] = session_id
        if len(self._senders) > self._max_senders:
            self._senders.popitem(last=False)

    def forget_session(self, policy_id: int, sender: str) -> None:
        self._senders.pop((policy_id, sender), None)
