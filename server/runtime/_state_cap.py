"""The cap on a session's persisted state (``max_state_bytes``): checked before it is written."""

from __future__ import annotations

from typing import Any

from server.db.hot import dumps_state
from server.runtime._store import Entry

DEFAULT_MAX_STATE_BYTES = 1_048_576


class StateTooLarge(Exception):
    """A new session whose start turn left a state past the cap: nothing is stored."""

    def __init__(self, entry: Entry) -> None:
        super().__init__(entry["message"])
        self.entry = entry


def state_text(session: Any, cap: int) -> tuple[str | None, Entry | None]:
    """The session's state as JSON text, or ``None`` and the error entry saying why not.

    The walk of ``state_fits`` stops at the cap, so a state that would be huge written out (a
    list shared many times over) is never expanded in memory."""
    why = session.state_problem(cap)
    if why is None:
        text = dumps_state(session.to_state())
        if len(text) <= cap:
            return text, None
        why = f"it would pass {cap} characters of JSON"
    return None, {
        "type": "error", "code": "state_too_large", "pointer": None,
        "message": f"this turn's session state cannot be kept: {why} (max_state_bytes = {cap}); "
        "the turn was not kept and the session is as it was before it",
    }
