"""Text normalisation for matching inputs (§7.1)."""

from __future__ import annotations


def normalize_text(s: str) -> str:
    """Trimmed, case-folded, inner whitespace collapsed to single spaces."""
    return " ".join(s.split()).casefold()
