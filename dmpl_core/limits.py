"""Resource limits (§2.8, §4.3): part of the semantics, overridable per session."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from .errors import DmplError


@dataclass(frozen=True)
class Limits:
    max_steps: int = 10_000
    max_acts: int = 100
    max_ms: float = 5_000
    max_sim_steps: int = 1_000_000
    max_collection: int = 100_000
    max_depth: int = 200
    # Elements and characters that operators may build in one turn (each simulated path of a
    # planning decision counts on from the real turn's figure): bounds a turn's memory.
    max_alloc: int = 2_000_000

    @classmethod
    def from_json(cls, data: dict[str, Any] | None) -> Limits:
        """Limits from ``{"max_acts": 3, ...}``; unknown keys or non-positive values are errors."""
        if not data:
            return cls()
        known = {f.name for f in fields(cls)}
        for key, value in data.items():
            if key not in known:
                raise DmplError(f"unknown limit {key!r}; known limits: {', '.join(sorted(known))}")
            if isinstance(value, bool) or not isinstance(value, int | float) or value <= 0:
                raise DmplError(f"limit {key!r} must be a positive number, got {value!r}")
        return cls(**data)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)
