"""Transcripts written in a line: the shorthand the context and waiting tests use."""

from __future__ import annotations

from dmpl_core.synthesis.transcripts import Transcript, Turn


def spec_transcript(tid: str, *spec: str) -> Transcript:
    """``a`` = system act ``a``, ``U`` = unlabelled user, ``U:x`` = user ``x``, ``E:x`` = event
    ``x``, ``?`` = an unlabelled (custom) system turn."""
    turns = []
    for s in spec:
        if s == "U":
            turns.append(Turn("user", None, "hm"))
        elif s.startswith("U:"):
            turns.append(Turn("user", s[2:], s[2:]))
        elif s.startswith("E:"):
            turns.append(Turn("event", s[2:], None))
        elif s == "?":
            turns.append(Turn("system", "custom", "free text"))
        else:
            turns.append(Turn("system", s, s))
    return Transcript(tid, tuple(turns))
